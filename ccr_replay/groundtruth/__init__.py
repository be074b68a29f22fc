"""groundtruth package."""

"""friction package."""

"""Parameters of the vision heuristic (thesis App. B, DESIGN §7).

All pixel parameters are given at the reference image width of 1280 px (the thesis' camera,
1280×720) and scaled by `image width / reference_width_px` for the image at hand
(`ScaledVisionParams`). At 640×480 the lattice stride is therefore 4 px and the seed disk radius
8 px.
"""

from __future__ import annotations

from dataclasses import dataclass

from ccr_replay.vision.errors import VisionError

__all__ = ["ScaledVisionParams", "VisionParams"]


@dataclass(frozen=True)
class VisionParams:
    """Frozen parameters of the App. B vision heuristic (defaults: DESIGN §7 reference values).

    Pixel quantities (`*_px`) refer to an image of width `reference_width_px`; they are scaled
    to the actual image width before use.
    """

    #: Image width [px] at which the pixel parameters below are given.
    reference_width_px: float = 1280.0
    #: Seed from the palm: palm centre (TCP) + this distance along n̂_h [m] (App. B, DESIGN §7).
    seed_offset_m: float = 0.03
    #: Fall-back palm seeds, tried after the App. B seed: these distances along n̂_h [m] ...
    fallback_seed_offsets_m: tuple[float, ...] = (0.015, 0.008)
    #: ... and each of the n̂_h distances (App. B's included) shifted by ± these along t̂_h [m].
    #: Why: the simulator's (and the lab's) objects carry a tag at the centroid; with its white
    #: quiet zone it covers the App. B seed on a 15 cm triangle or a 10 cm square, and a seed
    #: disk on the tag fills only a cell or the quiet-zone ring. The largest valid blob wins
    #: (see `run_heuristic`). Empty tuples = App. B only.
    fallback_seed_lateral_m: tuple[float, ...] = (0.03,)
    #: Fall-back seeds when seeding from the previous estimate: the centroid (App. B) first,
    #: then the points centroid + f·(v_i − centroid) for each previous vertex v_i, f = this
    #: (0 = App. B only; 0.7 clears a centred tag with quiet zone on the library's shapes).
    fallback_vertex_fraction: float = 0.7
    #: Half length l of the palm contact segment [m] (DESIGN §2: 2l = 0.10 m).
    palm_half_length_m: float = 0.05
    #: A valid blob with at least 3 lattice points within this distance of the palm contact
    #: segment [px at reference width; 1.5 δ] is the object (it lies along the palm): no
    #: further seed is tried.
    palm_touch_px: float = 12.0
    #: A valid blob covering at least this fraction of the previous estimate's area is the
    #: object (when seeding from the previous estimate): no further seed is tried.
    previous_area_fraction: float = 0.5
    #: The palm seed is used while the normal force F_n exceeds this [N]; otherwise the seed is
    #: the mean of the previous estimate's vertices.
    seed_contact_force_n: float = 2.0
    #: Radius of the disk of seed lattice points around the seed pixel [px at reference width].
    seed_radius_px: float = 16.0
    #: Lattice stride δ of the sparse flood fill [px at reference width] ("coarse mode").
    lattice_stride_px: float = 8.0
    #: A point joins the blob when the Euclidean BGR distance to the blob's running mean colour
    #: is at most this [grey levels, 0–255 per channel].
    color_distance: float = 28.0
    #: Random tests near the boundary: this many tests at randomly picked boundary points ...
    random_picks: int = 100
    #: ... plus this many tests at every boundary point.
    tests_per_boundary_point: int = 6
    #: Seed of the random tests' generator; a fresh generator is made per frame, so the same
    #: frame (and seed pixel) always gives the same answer.
    rng_seed: int = 0
    #: App. A hull estimator settings for vision: number of directions, filter gain α,
    #: Δ_max ratio and curvature threshold (DESIGN §7).
    hull_directions: int = 16
    hull_alpha: float = 0.9
    hull_delta_max_ratio: float = 10.0
    hull_curvature_threshold: float = -0.5
    #: Same-colour lattice components within this many lattice steps of the blob join it
    #: (a large tag can split the face into pieces the lattice cannot connect); 0 = off.
    merge_gap_steps: int = 3
    #: Fewer accepted lattice points than this means the seed does not sit on a visible object
    #: face (palm or another body in the way, object out of view): failure kind "occluded".
    min_blob_points: int = 12
    #: A blob that reaches the image border is not a whole object (clipped by the image frame,
    #: or the fill leaked into the background): failure kind "occluded". False keeps such blobs.
    reject_border_blobs: bool = True
    #: Hull polygons with an area below this [px² at reference width] are "degenerate_hull".
    min_hull_area_px2: float = 400.0
    #: Offset of the object's camera-facing face from the plane P along z_P [m]: the pixel rays
    #: are intersected with the plane z_P = face_offset_m. The simulator's objects are prisms
    #: centred on P; their front face is at half the extrusion depth.
    face_offset_m: float = 0.03

    def scaled(self, width_px: int) -> ScaledVisionParams:
        """The pixel parameters for an image `width_px` wide (DESIGN §7: scale by width/1280)."""
        if width_px <= 0:
            raise VisionError(f"vision: image width must be > 0, got {width_px}")
        self.validate()
        scale = width_px / self.reference_width_px
        stride = max(1, round(self.lattice_stride_px * scale))
        return ScaledVisionParams(
            stride=stride,
            seed_radius=self.seed_radius_px * scale,
            min_hull_area=self.min_hull_area_px2 * scale * scale,
        )

    def validate(self) -> None:
        """Raise `VisionError` naming the field when a value is out of range."""
        positive = (
            "reference_width_px",
            "seed_radius_px",
            "lattice_stride_px",
            "color_distance",
            "hull_alpha",
            "hull_delta_max_ratio",
        )
        for name in positive:
            value = getattr(self, name)
            if not value > 0:
                raise VisionError(f"vision config '{name}' must be > 0, got {value}")
        if self.hull_alpha > 1.0:
            raise VisionError(f"vision config 'hull_alpha' must be <= 1, got {self.hull_alpha}")
        if self.hull_directions < 3:
            raise VisionError(
                f"vision config 'hull_directions' must be >= 3, got {self.hull_directions}"
            )
        for name in ("random_picks", "tests_per_boundary_point", "min_blob_points",
                     "merge_gap_steps"):
            if getattr(self, name) < 0:
                raise VisionError(f"vision config '{name}' must be >= 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class ScaledVisionParams:
    """Pixel parameters scaled to one image width."""

    #: Lattice stride δ [px], an integer ≥ 1.
    stride: int
    #: Seed disk radius [px].
    seed_radius: float
    #: Minimum hull area [px²].
    min_hull_area: float

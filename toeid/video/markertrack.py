"""What tracking a clip gives: marker positions, the signal and their provenance."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from toeid.video.timebase import TimeBase

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BLUR_FLOOR_PX", "MarkerTrack"]

#: Blur estimates below this [px] are what H.264 coding of a sharp moving marker gives
#: (0.5–1.5 px on generated clips without blur).
BLUR_FLOOR_PX = 2.0


@dataclass(frozen=True)
class MarkerTrack:
    """Marker positions and the angle (or displacement) signal of a clip.

    Attributes:
        t: (N,) frame times [s] from the time base; clip time, so ``t[0]`` is the
            first used frame's time (0 unless ``start`` skipped frames).
        positions: (N, M, 2) centroids (x right, y down) [px]; M = 2, or 1 in
            one-marker mode; NaN where lost.
        bridged: (N,) True where a short dropout was bridged by interpolation.
        signal: (N,) absolute unwrapped angle of the line marker 1 → marker 2,
            counter-clockwise as seen [rad]; in one-marker mode the angle about the
            pivot [rad] or the displacement along the principal axis [px].
        quantity: ``"angle"`` or ``"displacement"``.
        timebase: Where ``t`` came from.
        exposure_blur_px: Motion blur length at the fastest frames [px], if measurable.
        warnings: Time-base and tracking warnings (also logged).
        source: Path, sha256, width, height, codec, roi, marker mode and more.
        frame_index: (N,) decoded frame index of each sample.
        exposure_fraction: Blur length over the distance moved in one frame interval
            at the fastest frames (≈ exposure time / frame interval), if measurable.
        marker_radius_px: Radius of each marker [px].
    """

    t: NDArray[np.float64]
    positions: NDArray[np.float64]
    bridged: NDArray[np.bool_]
    signal: NDArray[np.float64]
    quantity: Literal["angle", "displacement"]
    timebase: TimeBase
    exposure_blur_px: float | None
    warnings: tuple[str, ...]
    source: dict[str, Any]
    frame_index: NDArray[np.int64] | None = None
    exposure_fraction: float | None = None
    marker_radius_px: tuple[float, ...] = ()

    def to_frame(self) -> pd.DataFrame:
        """Per-frame table: frame, t_s, x1_px, y1_px[, x2_px, y2_px], angle_rad|disp_px, bridged."""
        import pandas as pd

        idx = self.frame_index if self.frame_index is not None else np.arange(self.t.size)
        cols: dict[str, Any] = {"frame": idx, "t_s": self.t}
        for m in range(self.positions.shape[1]):
            cols[f"x{m + 1}_px"] = self.positions[:, m, 0]
            cols[f"y{m + 1}_px"] = self.positions[:, m, 1]
        cols["angle_rad" if self.quantity == "angle" else "disp_px"] = self.signal
        cols["bridged"] = self.bridged
        return pd.DataFrame(cols)

    def summary(self) -> str:
        """A few lines for people: frames, rate, time base, markers, warnings."""
        tb = self.timebase
        span = float(self.t[-1] - self.t[0]) if self.t.size else 0.0
        lines = [
            f"tracked {tb.n_frames} frames over {span:.3f} s at {tb.frame_rate:.2f} fps "
            f"(time base: {tb.source}{', variable frame rate' if tb.variable_frame_rate else ''})",
            f"markers: {self.positions.shape[1]} ({self.source.get('marker_polarity', '?')}), "
            f"{int(self.bridged.sum())} frame(s) bridged",
        ]
        if self.exposure_blur_px is not None:
            floor = (
                " (within the ~1.5 px that coding noise alone gives: no blur measurable)"
                if self.exposure_blur_px < BLUR_FLOOR_PX
                else ""
            )
            lines.append(
                f"motion blur at the fastest frames: {self.exposure_blur_px:.1f} px{floor}"
            )
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

"""Every threshold the marker tracker uses, named, with its unit and why it has its value.

:data:`TUNING` is the one instance the tracker reads; a study of a threshold passes
another (``dataclasses.replace(TUNING, ...)``) to the functions that take one. The
appearance follower's own tuning is :data:`toeid.video.appearance.LOOK`.

Sizes are in px, or in marker radii where a marker's size sets them; ``r_eff`` is
the marker radius plus half its blur streak. Values were set on the generated scene
matrix (``benchmarks/bench_video_scenes.py``) and the real clips of the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TUNING", "TrackerTuning"]


@dataclass(frozen=True)
class TrackerTuning:
    """How markers are found, followed and told from look-alikes.

    Acquisition (the first frames):
        detect_s: How long into the clip markers are looked for before giving up [s]
            (a finger may hide one at first).
        detect_every_frame: Detection tries made in consecutive frames before the
            tries thin out.
        detect_rate: Detection tries per second of clip after that, and looks per
            second for a marker hidden at first once the toe moves [1/s].
        detect_slow: Once the toe moves, every ``detect_slow``-th of those looks is
            also made while no candidate moves yet (~4 a second at 20).
        prune_every: Frames between looks for the marker pair, and for static
            look-alikes to drop.
        prune_every_one: The same in one-marker mode: it has no partner to check its
            motion against, so it waits longer.
        moves_px: Motion range above which a candidate clearly moves [px]: its robust
            range when the pair is looked for and look-alikes dropped, its range over
            the last ``in_step_frames`` when two followers are compared.
        static_px: Robust motion range at or below which a candidate is static over
            the clip [px] (a still one's centroid noise is ~0.1 px).
        off_limits_size: A dropped still look-alike stays off limits unless it is
            this many times larger than the markers (a shade a marker may pass over).
        progress_every: Frames between progress reports.

    Prediction window (where a follower looks next):
        window_radii, window_px: Half-size of the window about the prediction, in
            ``r_eff`` plus px: the marker and the prediction's error at rest.
        window_speed: Half-size added per px/frame of speed (the prediction's error
            grows with the step).
        window_accel: Half-size added per px/frame² of (capped) acceleration.
        accel_slack_px: The acceleration used is capped at the speed plus this [px/frame]:
            a sampled oscillation changes its velocity by at most ~ω·dt of itself a
            frame (about 1 at 6 frames a cycle); a larger step was a bad location.
        coast_frames: Frames a lost marker's velocity is extrapolated over (a hidden
            marker does not keep flying off).
        loss_growth: Largest factor by which a window grows with frames lost.
        window_max_radii, window_max_px: Largest half-size [radii, px].
        still_after: Frames lost in a row after which the marker is looked for as it
            looks when still (no blur streak).

    The motion model:
        ref_rate: Weight of a new location in the running mass and peak references.
        turn_speed_px: Least speed of a reversal counted as a turn of the swing [px/frame].
        streak_motion: Longest blur streak believed, as a share of the distance moved
            in one frame interval (the exposure is never longer than the interval).
        streak_noise_px: Added to it (coding noise; before any motion, to the detected
            blob's elongation) [px].
        blur_max_radii, blur_max_px: Largest blur estimate kept [radii, px] (one bad
            frame must not widen the window for good).
        still_px: Range of locations within which a candidate is still [px].
        motion_percentiles: Percentiles of the positions whose range is the robust
            motion range [%].

    The wide search (a jump, a loss, a low frame rate):
        wide_radii: Margin about the area swept so far, in marker radii ...
        wide_share: ... or as a share of the region's smaller side, the larger.
        wide_growth: Largest factor by which the margin grows with frames lost.
        same_size: Radius ratios of a new blob that may be a lost follower's marker.

    Telling the marker from something else:
        mass_band: Located mass, as a share of the running reference, that may be
            the marker (a blur streak keeps the mass; grain rarely matches it).
        relaxed_mass_band: The same in the relaxed search for a marker under a
            shadow or a contrast drop.
        like_mass: Largest |log(mass / reference)| of a location taken as the marker
            without comparing it with others.
        bg_step_levels, bg_step_peak: Largest change of the surroundings' level from
            the last frame [grey levels, or share of the peak contrast, the larger]:
            the link's shade about the marker changes only as the light does.
        near_radii, near_px: Largest distance from the prediction of a centroid taken
            directly, and of a component with busy surroundings, in ``r_eff`` plus px.
        on_radii, on_px: Distance within which it is taken without checking its
            surroundings (a window on grain finds a centroid anywhere).
        busy_ratio, busy_levels: Surroundings busier than this ratio times the
            detected marker's ring spread plus these grey levels are grain, not
            the plain link about a marker.
        moved_near_px: Places within this of the marker's last or first place [px,
            beyond its radius] are not checked against the first frame.
        scene_window_px: Window, beyond the radius, compared with the first frame [px].

    The threshold search in a window:
        level_share: Threshold, as a share of the marker's peak contrast.
        streak_level: Second threshold, as a share of the first: a streak spreads
            the mass over its length and lowers the peak.
        relaxed_level: Threshold of the relaxed search, as a share of the window's
            largest contrast.
        hat_radii, hat_px: Side of the top-hat the relaxed search takes the contrast
            with, in ``r_eff`` plus px: a hat a little wider than the marker keeps it
            and drops a broad shade.
        area_min, area_max, area_pad_px: Component areas that may be the marker, as
            shares of its disk's area (plus px² above).
        max_ranked: Components located at most (nearest first), once one is kept (a
            direct search goes on until it has one).
        near_scale: Distances from the prediction count against a component in
            units of this share of the window's side ...
        wide_scale_radii, wide_scale_px, wide_weight: ... and in the wide search in
            ``r_eff`` plus px, at this weight (there is no prediction to trust).
        iterations_near, iterations_component: Centroid iterations at the prediction,
            and at a component.

    Partners on the link:
        on_link: Largest miss of a partner's distance, in blurred marker sizes (see
            ``link_slack_px``), of a place that keeps the link.
        link_slack_px: Added to the blurred size [px].
        link_miss_cap: Largest miss counted [blurred sizes].

    Streaks longer than the centroid's window:
        widen_steps: Times the window is grown to hold the whole streak.
        widen_cap_radii: Largest radius plus half-streak the window is grown to, in
            marker radii (past a few the window reaches the link's edges).
        widen_margin_px: The centroid's window reaches this far beyond ``r_eff`` [px]:
            a streak within half of it is held already; a grown window is the
            radius plus half-streak plus all of it.
        widen_floor: Contrast floor of the wider window, as a share of the peak.
        widen_drift_px: Largest move of the centroid beyond half the streak [px].

    Followers on one marker, and partners:
        partner_frames: Frames over which a partner's distance is checked.
        partner_least: Fewest frames both must be located in.
        partner_px, partner_share: Largest range of that distance [px, or share of it].
        same_marker_px: Two followers whose markers are nearer than half their radii
            plus this are on one marker [px].
        held_px: A new blob this near (Manhattan, beyond twice the radii) to a held
            or dropped marker is that marker [px].
        recover_frames, recover_every: A still look-alike lost for longer than
            ``recover_frames`` searches wide only every ``recover_every`` frames.
        in_step_frames: Frames over which two followers' offset is compared: pieces
            of one object (the flakes of a glittery ball), each placed by its look,
            keep it while they move; two markers on a turning link do not.
        in_step_share: Share of those frames both must be located in.
        in_step_px: Largest deviation from the median offset in three frames of four [px].

    Choosing among the candidates while following:
        located_share: Share of the frames since found in which a follower must be
            located to count (one lost in most wanders over grain).
        pair_margin: The best rigid pair is final when the next one fits this many
            times worse.
        nested_size, nested_inside, nested_contrast: A blob inside a blob of the other
            polarity this many times larger (its centre within the larger radius less
            this share of its own) that stands out at least this share as much is part
            of it (a highlight on a ball).
    """

    detect_s: float = 4.0
    detect_every_frame: int = 5
    detect_rate: float = 20.0
    detect_slow: int = 5
    prune_every: int = 8
    prune_every_one: int = 32
    moves_px: float = 3.0
    static_px: float = 1.0
    off_limits_size: float = 1.5
    progress_every: int = 64

    window_radii: float = 2.0
    window_px: float = 4.0
    window_speed: float = 0.75
    window_accel: float = 1.5
    accel_slack_px: float = 2.0
    coast_frames: int = 2
    loss_growth: int = 6
    window_max_radii: float = 40.0
    window_max_px: float = 40.0
    still_after: int = 2

    ref_rate: float = 0.1
    turn_speed_px: float = 1.0
    streak_motion: float = 1.5
    streak_noise_px: float = 2.0
    blur_max_radii: float = 4.0
    blur_max_px: float = 4.0
    still_px: float = 1.0
    motion_percentiles: tuple[float, float] = (2.0, 98.0)

    wide_radii: float = 6.0
    wide_share: float = 0.3
    wide_growth: int = 3
    same_size: tuple[float, float] = (0.5, 2.0)

    mass_band: tuple[float, float] = (0.5, 2.0)
    relaxed_mass_band: tuple[float, float] = (0.2, 5.0)
    like_mass: float = 0.25
    bg_step_levels: float = 12.0
    bg_step_peak: float = 0.35
    near_radii: float = 0.5
    near_px: float = 1.0
    on_radii: float = 0.25
    on_px: float = 0.5
    busy_ratio: float = 2.0
    busy_levels: float = 6.0
    moved_near_px: float = 2.0
    scene_window_px: float = 1.5

    level_share: float = 0.5
    streak_level: float = 0.5
    relaxed_level: float = 0.4
    hat_radii: float = 2.0
    hat_px: float = 5.0
    area_min: float = 0.25
    area_max: float = 6.0
    area_pad_px: float = 20.0
    max_ranked: int = 12
    near_scale: float = 0.5
    wide_scale_radii: float = 4.0
    wide_scale_px: float = 10.0
    wide_weight: float = 0.1
    iterations_near: int = 2
    iterations_component: int = 3

    on_link: float = 0.5
    link_slack_px: float = 2.0
    link_miss_cap: float = 2.0

    widen_steps: int = 2
    widen_cap_radii: float = 3.0
    widen_margin_px: float = 1.5
    widen_floor: float = 0.25
    widen_drift_px: float = 1.0

    partner_frames: int = 8
    partner_least: int = 3
    partner_px: float = 2.0
    partner_share: float = 0.01
    same_marker_px: float = 1.0
    held_px: float = 2.0
    recover_frames: int = 3
    recover_every: int = 8
    in_step_frames: int = 16
    in_step_share: float = 0.75
    in_step_px: float = 1.0

    located_share: float = 0.5
    pair_margin: float = 3.0
    nested_size: float = 1.5
    nested_inside: float = 0.5
    nested_contrast: float = 0.25


#: The tuning the tracker uses.
TUNING = TrackerTuning()

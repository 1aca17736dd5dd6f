import math

import numpy as np
import pytest

from toeid.errors import DataError
from toeid.vibration import free_decay_signal, read_track_csv

WN, ZETA = 60.3324, 0.0181


def _signal(fs=120):
    return free_decay_signal(fs, noise=math.radians(0.05), rng=9)


def test_tracker_single_track_angle_in_degrees(tmp_path):
    t, theta = _signal()
    rows = ["mass A", "t,θ (deg)"] + [
        f"{a:.6f},{math.degrees(b):.5f}" for a, b in zip(t, theta, strict=True)
    ]
    path = tmp_path / "tracker.csv"
    path.write_text("\n".join(rows), encoding="utf-8")
    series = read_track_csv(path)
    assert series.quantity == "angle"
    assert np.allclose(series.signal, theta, atol=1e-6)
    assert series.source["angle_unit"] == "deg"
    assert not series.warnings


def test_tracker_multi_track_positions_with_y_up(tmp_path):
    t, theta = _signal()
    r1, r2 = 0.04, 0.11  # metres, world coordinates, y up
    lines = ["#multi:", "\tmass A\t\tmass B\t", "t\tx\ty\tx\ty"]
    for a, b in zip(t, theta, strict=True):
        lines.append(
            f"{a:.6E}\t{r1 * math.cos(b):.6E}\t{r1 * math.sin(b):.6E}"
            f"\t{r2 * math.cos(b):.6E}\t{r2 * math.sin(b):.6E}"
        )
    lines[10] = f"{t[7]:.6E}\t\t\t\t"  # a frame without steps
    path = tmp_path / "multi.txt"
    path.write_text("\n".join(lines), encoding="utf-8")
    series = read_track_csv(path)
    assert series.quantity == "angle"
    assert series.positions is not None and series.positions.shape[1:] == (2, 2)
    good = np.isfinite(series.signal)
    assert np.count_nonzero(~good) == 1
    assert np.allclose(series.signal[good], np.delete(theta, 7), atol=1e-5)


def test_kinovea_style_milliseconds_semicolons_and_decimal_commas(tmp_path):
    t, theta = _signal()
    lines = ["Time (ms);X1 (px);Y1 (px);X2 (px);Y2 (px)"]
    for a, b in zip(t, theta, strict=True):
        x2, y2 = 300 + 180 * math.cos(b), 200 - 180 * math.sin(b)  # pixels: y down
        lines.append(f"{a * 1000:.3f};300,0;200,0;{x2:.4f};{y2:.4f}".replace(".", ","))
    path = tmp_path / "kinovea.csv"
    path.write_text("\n".join(lines), encoding="utf-8")
    series = read_track_csv(path)
    assert series.t[1] == pytest.approx(t[1], abs=1e-6)
    assert np.allclose(series.signal, theta, atol=1e-5)  # y flipped back: counter-clockwise


def test_unitless_angle_is_guessed_and_said(tmp_path):
    t, theta = _signal()
    path = tmp_path / "a.csv"
    path.write_text("t,theta\n" + "\n".join(f"{a},{b}" for a, b in zip(t, theta, strict=True)))
    series = read_track_csv(path)
    assert np.allclose(series.signal, theta)
    assert any("no unit" in w and "radians" in w for w in series.warnings)


def test_one_marker_gives_a_displacement_or_an_angle_about_the_pivot(tmp_path):
    t, theta = _signal()
    xs, ys = 320 + 150 * np.cos(theta), 240 - 150 * np.sin(theta)
    path = tmp_path / "one.csv"
    path.write_text(
        "t_s,x1_px,y1_px\n" + "\n".join(f"{a},{b},{c}" for a, b, c in zip(t, xs, ys, strict=True))
    )
    disp = read_track_csv(path)
    assert disp.quantity == "displacement"
    assert np.ptp(disp.signal) == pytest.approx(150 * np.ptp(np.sin(theta)), rel=1e-3)
    pivoted = read_track_csv(path, pivot=(320.0, 240.0))
    assert pivoted.quantity == "angle"
    assert np.allclose(pivoted.signal, theta, atol=1e-9)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("", "empty"),
        ("x,y\n1,2\n3,4\n", "no time column"),
        ("t,foo\n" + "\n".join(f"{i},{i}" for i in range(30)), "no angle column and no marker"),
        ("t,θ\n" + "\n".join(f"{i},{i}" for i in range(5)), "only 5 rows"),
        (
            "t,θ\n" + "\n".join(f"{i % 3},{i}" for i in range(30)),
            r"time does not increase at line 5 \(0.002 s → 0 s\)",
        ),
        (
            "t,θ\n0:00:01,1\n" + "\n".join(f"{i},{i}" for i in range(30)),
            r"column 't', line 2 \(data row 1\): '0:00:01' is not a number",
        ),
    ],
)
def test_bad_track_files_raise_clear_errors(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(DataError, match=message):
        read_track_csv(path)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(DataError, match="not found"):
        read_track_csv(tmp_path / "nope.csv")
    path = tmp_path / "clip.mp4"
    path.write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(100))
    with pytest.raises(DataError, match="not a text file"):
        read_track_csv(path)


def test_kinovea_time_without_a_unit_is_read_as_milliseconds_and_said(tmp_path):
    # Kinovea's trajectory export: a title block, 'Time;X;Y', integer milliseconds.
    t, theta = _signal()
    lines = ["Key frames", "", "Trajectory 1", "Time;X;Y"]
    for a, b in zip(t, theta, strict=True):
        x, y = 300 + 150 * math.cos(b), 200 - 150 * math.sin(b)
        lines.append(f"{a * 1000:.0f};{x:.2f};{y:.2f}".replace(".", ","))
    path = tmp_path / "kinovea.csv"
    path.write_text("\n".join(lines), encoding="utf-8")
    series = read_track_csv(path)
    assert series.t[-1] == pytest.approx(t[-1], abs=1e-3)
    assert series.source["time_unit"] == "ms"
    assert any("read as milliseconds" in w for w in series.warnings)


def test_own_track_csv_keeps_bridged_frames_out_of_the_fit_after_a_round_trip(tmp_path):
    from toeid.vibration import identify_track, write_track_csv
    from toeid.video import make_vibration_clip, track_video

    clip = tmp_path / "c.mp4"
    make_vibration_clip(
        clip, fps=120.0, duration=1.0, hold_s=0.15, noise=2.0, occlusions=((1, 50, 53),), rng=2
    )
    track = track_video(clip)
    assert track.bridged.sum() == 4
    csv = write_track_csv(tmp_path / "track.csv", track)
    series = read_track_csv(csv)
    assert series.bridged is not None
    assert np.array_equal(series.bridged, track.bridged)
    a = identify_track(track, inertia=1.906e-4)
    b = identify_track(series, inertia=1.906e-4)
    assert b.fit.n_samples == a.fit.n_samples
    assert b.zeta == pytest.approx(a.zeta, rel=1e-6)
    assert b.omega_n == pytest.approx(a.omega_n, rel=1e-8)


def test_unitless_small_angles_in_degrees_are_not_taken_for_radians(tmp_path):
    # Tracker writes θ in degrees by default, without a unit; a 5° swing about 0° never
    # exceeds 2π, but a 10-"radian" peak-to-peak swing is no toe.
    t, theta = free_decay_signal(120, rest_angle=0.0, release=math.radians(5.0), rng=2)
    path = tmp_path / "tracker.csv"
    rows = ["protractor A", "t,θ"] + [
        f"{a:.6f},{math.degrees(b):.4f}" for a, b in zip(t, theta, strict=True)
    ]
    path.write_text("\n".join(rows), encoding="utf-8")
    series = read_track_csv(path)
    assert np.allclose(series.signal, theta, atol=1e-5)
    assert any("read as degrees (they span more than 1" in w for w in series.warnings)


def test_tracker_point_mass_table_uses_positions_not_polar_angles(tmp_path):
    # A full Tracker point-mass export: θr is the angle about Tracker's origin (here not
    # the joint), θv the velocity's direction; neither is the toe angle.
    t, theta = _signal()
    lines = ["mass A", "t\tx\ty\tr\tθr\tvx\tvy\tθv\tstep\tframe"]
    for i, (a, b) in enumerate(zip(t, theta, strict=True)):
        x, y = 0.3 + 0.11 * math.cos(b), -0.2 + 0.11 * math.sin(b)
        lines.append(
            f"{a:.6E}\t{x:.6E}\t{y:.6E}\t{math.hypot(x, y):.6E}\t"
            f"{math.degrees(math.atan2(y, x)):.3f}\t\t\t\t{i}\t{i}"
        )
    path = tmp_path / "tracker_full.txt"
    path.write_text("\n".join(lines), encoding="utf-8")
    series = read_track_csv(path)
    assert series.quantity == "displacement"
    assert series.source["signal"] == "displacement along the principal axis"
    # Displacement along the chord ∝ the angle: correlation with the true swing.
    good = np.isfinite(series.signal)
    r = np.corrcoef(series.signal[good], theta[good])[0, 1]
    assert abs(r) > 0.999


def test_displacement_from_a_file_keeps_the_files_unit_in_the_summary(tmp_path):
    from toeid.vibration import identify_track

    t, theta = _signal()
    lines = ["mass A", "t,x,y"] + [
        f"{a:.6f},{0.11 * math.cos(b):.7f},{0.11 * math.sin(b):.7f}"
        for a, b in zip(t, theta, strict=True)
    ]
    path = tmp_path / "one.csv"
    path.write_text("\n".join(lines), encoding="utf-8")
    ident = identify_track(read_track_csv(path), inertia=1.906e-4)
    assert ident.unit == "file units"
    assert " px" not in ident.summary()
    assert "amplitudes and friction are in file units" in ident.summary()


def test_tab_separated_decimal_commas_and_a_utf16_export_are_read(tmp_path):
    # The old reader took decimal commas only from ';' files; the cells decide now.
    t, theta = _signal()
    lines = ["Time (ms)\tθ (°)"]
    lines += [
        f"{a * 1e3:.4f}\t{math.degrees(b):.6f}".replace(".", ",")
        for a, b in zip(t, theta, strict=True)
    ]
    path = tmp_path / "tab.txt"
    path.write_bytes("\r\n".join(lines).encode("utf-16"))
    series = read_track_csv(path)
    assert series.source["time_unit"] == "ms" and series.source["angle_unit"] == "deg"
    np.testing.assert_allclose(series.t, t, atol=1e-7)
    np.testing.assert_allclose(series.signal, theta, atol=1e-7)
    assert not series.warnings


def test_a_semicolon_track_with_decimal_points_is_read_as_written(tmp_path):
    t, theta = _signal()
    lines = ["t (s);angle_rad"] + [f"{a:.6f};{b:.7f}" for a, b in zip(t, theta, strict=True)]
    path = tmp_path / "semi.csv"
    path.write_text("\n".join(lines), encoding="utf-8")
    series = read_track_csv(path)
    np.testing.assert_allclose(series.signal, theta, atol=1e-7)


def test_an_angle_column_in_a_length_unit_is_refused(tmp_path):
    t, theta = _signal()
    path = tmp_path / "mm.csv"
    path.write_text(
        "t_s,angle [mm]\n" + "\n".join(f"{a},{b}" for a, b in zip(t, theta, strict=True))
    )
    with pytest.raises(
        DataError, match=r"angle column 'angle \[mm\]' is in 'mm', not an angle unit"
    ):
        read_track_csv(path)


def test_a_single_glitched_sample_is_named_by_its_line(tmp_path):
    t, theta = free_decay_signal(240, noise=math.radians(0.02), rng=6)
    bad = theta.copy()
    bad[400] = 100.0  # one mis-clicked frame
    with pytest.raises(DataError, match=r"jumps off its neighbours at line\(s\) 402 \(at"):
        read_track_csv(_angles(tmp_path / "glitch.csv", t, bad))
    assert read_track_csv(_angles(tmp_path / "clean.csv", t, theta)).signal.size == t.size


def _angles(path, t, theta):
    rows = "".join(f"{a},{b}\n" for a, b in zip(t, theta, strict=True))
    path.write_text("t_s,angle_rad\n" + rows)
    return path


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_an_angle_that_wraps_at_a_half_turn_is_read_as_one_motion(tmp_path, unit):
    """Tracker gives θ in (−180°, 180°]: a link pointing left crosses the end of the range."""
    t, theta = _signal()
    turned = theta - theta[-1] + math.pi  # at rest pointing left: swings across ±π
    wrapped = np.angle(np.exp(1j * turned))
    assert np.ptp(wrapped) > 6  # the file itself jumps by a full turn
    values = np.degrees(wrapped) if unit == "deg" else wrapped
    path = tmp_path / "wrapped.csv"
    rows = "".join(f"{a:.6f},{b:.8f}\n" for a, b in zip(t, values, strict=True))
    path.write_text(f"t (s),theta ({unit})\n" + rows, encoding="utf-8")
    series = read_track_csv(path)
    assert np.allclose(series.signal - series.signal[0], turned - turned[0], atol=1e-6)


def test_units_the_values_cannot_be_in_are_refused_with_the_likely_one(tmp_path):
    t, theta = _signal()
    degrees = tmp_path / "deg_as_rad.csv"
    rows = "".join(f"{a:.6f},{math.degrees(b):.5f}\n" for a, b in zip(t, theta, strict=True))
    degrees.write_text("t (s),theta (rad)\n" + rows, encoding="utf-8")
    with pytest.raises(DataError, match=r"more than half a turn.*name the column 'theta \(deg\)'"):
        read_track_csv(degrees)
    millis = tmp_path / "ms_as_s.csv"
    rows = "".join(f"{1e3 * a:.4f},{b:.7f}\n" for a, b in zip(t, theta, strict=True))
    millis.write_text("t (s),theta (rad)\n" + rows, encoding="utf-8")
    with pytest.raises(DataError, match=r"steps by 8\.333 s.*name the column 't \(ms\)'"):
        read_track_csv(millis)

"""Decoding ahead in a background thread hands over the frames decoding in line gives."""

from __future__ import annotations

import threading
from collections.abc import Generator
from pathlib import Path

import numpy as np
import pytest

from toeid.errors import VideoError
from toeid.video.decode import DecodedFrame, _ahead, iter_frames
from toeid.video.synth import make_vibration_clip


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("decode") / "clip.mp4"
    make_vibration_clip(path, fps=60.0, duration=1.0, noise=2.0, rng=5, supersample=2)
    return path


def _decode_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "toeid-decode"]


@pytest.mark.parametrize("color", [False, True])
def test_frames_decoded_ahead_equal_frames_decoded_in_line(clip: Path, color: bool) -> None:
    inline = [
        (f.index, f.time, f.gray.copy(), None if f.bgr is None else f.bgr[5:60, 7:90])
        for _, f in iter_frames(clip, color=color, threads=False)
    ]
    ahead = [
        (f.index, f.time, f.gray.copy(), None if f.bgr is None else f.bgr[5:60, 7:90])
        for _, f in iter_frames(clip, color=color, threads=True)
    ]
    assert len(inline) == len(ahead) == 60
    for a, b in zip(inline, ahead, strict=True):
        assert a[0] == b[0] and a[1] == b[1]
        np.testing.assert_array_equal(a[2], b[2])
        if color:
            np.testing.assert_array_equal(a[3], b[3])
    assert not _decode_threads()


def test_a_caller_that_stops_early_leaves_no_decoding_thread(clip: Path) -> None:
    frames = iter_frames(clip)
    for _, frame in frames:
        if frame.index == 3:
            break
    assert _decode_threads()  # still decoding ahead, waiting for the caller
    frames.close()
    assert not _decode_threads()


def test_a_failure_while_decoding_ahead_reaches_the_caller() -> None:
    def frames() -> Generator[DecodedFrame, None, None]:
        for k in range(3):
            yield DecodedFrame(index=k, time=k / 60, gray=np.zeros((4, 4), np.uint8))
        raise VideoError("decoding failed at frame 3")

    seen = []
    with pytest.raises(VideoError, match="frame 3"):
        for frame in _ahead(frames()):
            seen.append(frame.index)
    assert seen == [0, 1, 2]
    assert not _decode_threads()


def _turned(src: Path, dst: Path) -> Path:
    """``src`` with its track header's display matrix turned by 90°, as phones store portrait."""
    import struct

    data = bytearray(src.read_bytes())
    k = data.find(b"tkhd")
    version = data[k + 4]
    # version and flags, the times, track id, reserved, duration; reserved, layer, group,
    # volume, reserved: then the 3×3 matrix (16.16 and 2.30 fixed point)
    matrix = k + 4 + 4 + (32 if version == 1 else 20) + 16
    height = struct.unpack(">I", data[matrix + 40 : matrix + 44])[0]
    data[matrix : matrix + 36] = struct.pack(
        ">9i", 0, 1 << 16, 0, -(1 << 16), 0, 0, height, 0, 1 << 30
    )
    dst.write_bytes(bytes(data))
    return dst


def test_a_clip_a_player_turns_is_said_and_its_roi_is_in_stored_pixels(clip: Path, tmp_path: Path):
    from toeid.errors import ParameterError
    from toeid.video import track_video

    turned = _turned(clip, tmp_path / "portrait.mp4")
    info = next(iter_frames(turned))[0]
    assert abs(info.rotation) == 90
    assert next(iter_frames(clip))[0].rotation == 0
    track = track_video(turned)
    assert any(f"shown turned by {info.rotation}°" in w for w in track.warnings)
    assert not any("turned" in w for w in track_video(clip).warnings)
    tall = (0, 0, 10, info.width + 10)
    with pytest.raises(ParameterError, match=r"frame as stored \(a player shows it turned by"):
        track_video(turned, roi=tall)

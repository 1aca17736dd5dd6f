"""Fuzz the URDF checks that run before Pinocchio (which crashes on a broken tree).

Every mutated URDF gives a clean ModelError or passes; one that passes is one tree,
checked here independently.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from conftest import DATA
from fuzzing import clean_or_valid
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toeid.robot.checks import check_urdf_file

FUZZ = settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
URDF = (DATA / "robots" / "surena3_like.urdf").read_text(encoding="utf-8")
LINKS = sorted(set(re.findall(r'<link name="([^"]+)"', URDF)))
JOINTS = re.findall(r'<joint name="[^"]+".*?</joint>', URDF, flags=re.S)


def _is_one_tree(text: str) -> bool:
    root = ET.fromstring(text)
    links = [link.get("name") for link in root.findall("link")]
    edges = [
        (j.find("parent").get("link"), j.find("child").get("link")) for j in root.findall("joint")
    ]  # type: ignore[union-attr]
    parents: dict[str, str] = {}
    for parent, child in edges:
        if child in parents or parent == child:
            return False
        parents[str(child)] = str(parent)
    roots = [name for name in links if name not in parents]
    if len(roots) != 1 or len(set(links)) != len(links):
        return False
    for name in links:  # walk up from every link: a cycle never reaches the root
        seen = set()
        while name in parents:
            if name in seen:
                return False
            seen.add(name)
            name = parents[name]
    return True


@st.composite
def mutated_urdf(draw: st.DrawFn) -> str:
    text = URDF
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["relink", "drop_joint", "drop_link", "dup", "mass", "splice"]))
        if kind == "relink":
            tag = draw(st.sampled_from(["parent", "child"]))
            spots = [m.start() for m in re.finditer(f"<{tag} link=", text)]
            if spots:
                at = draw(st.sampled_from(spots))
                end = text.index("/>", at)
                name = draw(st.sampled_from([*LINKS, "nowhere", ""]))
                text = text[:at] + f'<{tag} link="{name}"' + text[end:]
        elif kind == "drop_joint":
            text = text.replace(draw(st.sampled_from(JOINTS)), "", 1)
        elif kind == "drop_link":
            name = draw(st.sampled_from(LINKS))
            text = re.sub(
                rf'  <link name="{name}">.*?</link>\n|  <link name="{name}"/>\n',
                "",
                text,
                count=1,
                flags=re.S,
            )
        elif kind == "dup":
            text = text.replace("</robot>", draw(st.sampled_from(JOINTS)) + "\n</robot>")
        elif kind == "mass":
            value = draw(st.sampled_from(["0", "-1", "nan", "inf", "x", "1e308", ""]))
            text = re.sub(r'<mass value="[^"]*"', f'<mass value="{value}"', text, count=1)
        else:
            at = draw(st.integers(0, len(text)))
            text = text[:at] + draw(st.text(alphabet='<>/"= &;!-[]', max_size=6)) + text[at:]
    return text


def test_the_unmutated_urdf_passes() -> None:
    check_urdf_file(DATA / "robots" / "surena3_like.urdf")
    assert _is_one_tree(URDF)


@FUZZ
@given(text=mutated_urdf())
def test_a_mutated_urdf_is_refused_cleanly_or_is_one_tree(tmp_path: Path, text: str) -> None:
    path = tmp_path / "robot.urdf"
    path.write_text(text, encoding="utf-8")
    passed = clean_or_valid(lambda: check_urdf_file(path) or True)
    if passed:
        assert _is_one_tree(text)


@FUZZ
@given(raw=st.binary(max_size=300))
def test_arbitrary_bytes_as_a_urdf_are_refused_cleanly(tmp_path: Path, raw: bytes) -> None:
    path = tmp_path / "robot.urdf"
    path.write_bytes(raw)
    clean_or_valid(lambda: check_urdf_file(path))

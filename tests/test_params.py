import pytest

from toeid.errors import ParameterError
from toeid.io import write_yaml
from toeid.params import read_toe_file, read_transmission_file

PAPER = {"stiffness": 0.6938, "damping": 0.000416, "inertia": 1.906e-4}


def _toe(tmp_path, **over):
    joint = {**PAPER, "natural_frequency": 60.3324, "damping_ratio": 0.0181, **over}
    return write_yaml(tmp_path / "toe.yaml", {"schema": "toeid/toe/1", "toe_joint": joint})


def test_paper_toe_values_load(tmp_path):
    toe = read_toe_file(_toe(tmp_path)).toe_joint
    assert toe.stiffness == pytest.approx(toe.inertia * toe.natural_frequency**2, rel=1e-3)


def test_toe_file_rejects_inconsistent_stiffness(tmp_path):
    with pytest.raises(ParameterError, match=r"toe.yaml:toe_joint.stiffness: .*K = J·ωn²"):
        read_toe_file(_toe(tmp_path, stiffness=2.0))


def test_toe_file_rejects_negative_inertia(tmp_path):
    with pytest.raises(ParameterError, match=r"toe_joint.inertia: must be > 0"):
        read_toe_file(_toe(tmp_path, inertia=-1.0))


def test_transmission_torque_follows_eq12(tmp_path):
    entry = {"torque_constant": 2.0, "inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}
    path = write_yaml(
        tmp_path / "t.yaml", {"schema": "toeid/transmission/1", "joints": {"knee": entry}}
    )
    knee = read_transmission_file(path).joints["knee"]
    assert knee.torque(qd=-0.5, qdd=3.0) == pytest.approx(2.0 * (0.787 * 3 - 5.375 * 0.5 - 2.852))


def test_transmission_raw_current_needs_matching_ki_unit(tmp_path):
    entry = {"torque_constant": 1.0, "inertia": 1, "viscous": 1, "coulomb": 1}
    entry["units"] = {"current": "raw"}
    path = write_yaml(
        tmp_path / "t.yaml", {"schema": "toeid/transmission/1", "joints": {"knee": entry}}
    )
    with pytest.raises(ParameterError, match=r"joints.knee.units.torque_constant"):
        read_transmission_file(path)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("inertia", -50.0),
        ("viscous", -1e-3),
        ("coulomb", -2.0),
        ("torque_constant", 0.0),
        ("torque_constant", -1.0),
    ],
)
def test_non_physical_transmission_values_are_loader_errors(tmp_path, key, value):
    entry = {"torque_constant": 2.0, "inertia": 0.787, "viscous": 5.375, "coulomb": 2.852}
    entry[key] = value
    path = write_yaml(
        tmp_path / "t.yaml", {"schema": "toeid/transmission/1", "joints": {"knee": entry}}
    )
    with pytest.raises(ParameterError) as info:
        read_transmission_file(path)
    assert f"t.yaml:joints.knee.{key}: " in str(info.value)
    assert str(value) in str(info.value)


def test_a_toe_file_whose_damping_disagrees_with_its_damping_ratio_is_refused(tmp_path):
    """C = 2ζ·J·ωn: a slipped exponent (1e6 for 4e-4) would cost a walk megajoules."""
    from toeid.params import read_toe_file

    wn = (0.6938 / 1.906e-4) ** 0.5
    body = "schema: toeid/toe/1\ntoe_joint:\n  stiffness: 0.6938\n  inertia: 1.906e-4\n"
    body += f"  natural_frequency: {wn}\n  damping_ratio: 0.0181\n"
    path = tmp_path / "toe.yaml"
    path.write_text(body + "  damping: 1.0e+6\n")
    with pytest.raises(ParameterError, match=r"toe_joint\.damping.*C = 2ζ·J·ωn"):
        read_toe_file(path)
    path.write_text(body + "  damping: 0.0004\n")  # the paper's C, to one figure
    assert read_toe_file(path).toe_joint.damping == 0.0004

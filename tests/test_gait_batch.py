import numpy as np
import pinocchio as pin
import pytest

from toeid.gait.batch import batch_kinematics, supports_batch
from toeid.gait.zmp import link_motion
from toeid.robot import load_robot


@pytest.mark.parametrize("rigid", [False, True])
def test_batch_kinematics_matches_pinocchio_per_sample(rigid):
    robot = load_robot(rigid_feet=rigid)
    model, data = robot.model, robot.model.createData()
    assert supports_batch(model)
    rng = np.random.default_rng(7)
    n = 25
    q = np.array(
        [pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) for _ in range(n)]
    )
    v = rng.normal(size=(n, model.nv))
    a = rng.normal(size=(n, model.nv))
    kin = batch_kinematics(model, q, v, a)
    ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i], a[i])
        for j in range(1, model.njoints):
            vel = pin.getVelocity(model, data, j, ref)
            acc = pin.getClassicalAcceleration(model, data, j, ref)
            assert np.allclose(kin.rot[i, j], data.oMi[j].rotation, atol=1e-12)
            assert np.allclose(kin.pos[i, j], data.oMi[j].translation, atol=1e-12)
            assert np.allclose(kin.omega[i, j], vel.angular, atol=1e-12)
            assert np.allclose(kin.vel[i, j], vel.linear, atol=1e-12)
            assert np.allclose(kin.alpha[i, j], acc.angular, atol=1e-11)
            assert np.allclose(kin.acc[i, j], acc.linear, atol=1e-11)


def test_link_motion_batch_equals_per_sample_pinocchio():
    robot = load_robot()
    model = robot.model
    rng = np.random.default_rng(3)
    n = 20
    q = np.array(
        [pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) for _ in range(n)]
    )
    v = rng.normal(size=(n, model.nv))
    a = rng.normal(size=(n, model.nv))
    fast = link_motion(robot, q, v, a, method="batch")
    slow = link_motion(robot, q, v, a, method="pinocchio")
    for name in ("com", "com_acc", "spin_rate"):
        assert np.allclose(getattr(fast, name), getattr(slow, name), atol=1e-11), name

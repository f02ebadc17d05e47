"""Writes kinematics_rust.json: the crate's own FK, Jacobians and IK results, printed by its
`kinematics` example (`examples/kinematics.rs`, independent of the Python package), for
test_kinematics.py to compare the bindings with.

    cargo build --release --example kinematics
    python python/tests/data/make_kinematics_rust.py target/release/examples/kinematics

Joint values are drawn here with numpy's seeded generator and passed as Python's shortest
round-trip decimal form, so the example parses the same f64 values the test passes.
"""

import json
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[3]
DATA = ROOT / "tests" / "data"
ROBOTS = {
    "ur5": ("ur5_robot.urdf", "base_link", "tool0"),
    "panda": ("panda.urdf", "panda_link0", "panda_hand_tcp"),
}


def run(exe, robot, *args):
    f, base, tip = ROBOTS[robot]
    cmd = [exe, str(DATA / f), "--base", base, "--tip", tip, *args, "--json"]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def nums(v):
    return ",".join(repr(float(x)) for x in v)


def main(exe):
    rng = np.random.default_rng(20261221)
    out = {"fk": [], "ik": []}
    for robot in ("ur5", "panda"):
        n = 6 if robot == "ur5" else 7
        for i in range(3):
            q = rng.uniform(-2.0, 2.0, n)
            r = run(exe, robot, "fk", "--q", nums(q))
            out["fk"].append({"robot": robot, "index": i, "q": list(q), **r})
        for i in range(2):
            # a reachable target (the FK of a configuration) and a seed near it
            q = rng.uniform(-1.0, 1.0, n)
            if robot == "panda":
                q[3] = -1.5 + 0.5 * q[3]  # panda_joint4 is within [-3.07, -0.07]
                q[5] = 1.5 + 0.5 * q[5]  # panda_joint6 within [-0.02, 3.75]
            pose = run(exe, robot, "fk", "--q", nums(q))["pose"]
            seed = q + rng.uniform(-0.1, 0.1, n)
            target = [x for row in pose for x in row]
            r = run(exe, robot, "ik", "--target", " ".join(repr(x) for x in target), "--seed", nums(seed))
            out["ik"].append({"robot": robot, "index": i, "target": pose, "seed": list(seed), **r})
    path = pathlib.Path(__file__).with_name("kinematics_rust.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main(sys.argv[1])

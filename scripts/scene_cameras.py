"""The ``stars`` camera of each registry model: frames both stars and the arm tracking them.

python scripts/scene_cameras.py        # prints one <camera> element per robot for its MJCF

The elements in ``src/interrobot/robots/assets/*.xml`` were made with this script, from
:func:`interrobot.render.default_camera` over the stars' desired paths and the arm's geoms
along their joint trajectories.
"""

from __future__ import annotations

import numpy as np

from interrobot.render import _arm_points, default_camera
from interrobot.robots import get_spec, load_robot, robot_names
from interrobot.scenarios import star_trajectory


def main() -> None:
    for name in robot_names():
        robot = load_robot(name)
        stars, arms, radii = [], [], []
        for key in ("1", "2"):
            traj = star_trajectory(robot, name, key)
            stars.append(traj.x)
            pts, r = _arm_points(robot.model, traj.q)
            arms.append(pts)
            radii.append(r)
        assert set(get_spec(name).stars) >= {"1", "2"}
        # A three-quarter view from the front right shows both stars (one faces the arm, the
        # other contains its forward direction); the planar arm's stars share its plane.
        azimuth = -110.0 if name == "planar2" else -140.0
        cam = default_camera(
            np.concatenate(stars),
            np.concatenate(arms),
            np.concatenate(radii),
            margin=1.1,
            azimuth=azimuth,
            elevation=-20.0,
        )
        print(f"{name}: {cam.mjcf()}")


if __name__ == "__main__":
    main()

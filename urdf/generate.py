"""Regenerate the shipped reference URDFs from their parameters in ``tsmc/reference.py``.

Run ``python urdf/generate.py`` after changing a parameter; ``tests/test_reference.py`` fails
while a committed file differs from what this script writes.
"""

from pathlib import Path

from tsmc.reference import rotary_pendulum_urdf, three_link_arm_urdf

HERE = Path(__file__).resolve().parent
FILES = {
    "mobayen2021_3dof.urdf": three_link_arm_urdf,
    "mobayen2021_pendulum.urdf": rotary_pendulum_urdf,
}


def main() -> None:
    for name, build in FILES.items():
        (HERE / name).write_text(build())
        print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()

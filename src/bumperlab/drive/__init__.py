"""Drives: the truck moves through the scene and the bumper decides frame by frame.

:mod:`~bumperlab.drive.motion` (kinematics), :mod:`~bumperlab.drive.odometry`
(the believed pose), :mod:`~bumperlab.drive.truth` (the rig's surfaces in the
path, for judging the run only), :mod:`~bumperlab.drive.filtering` (where the
temporal bumper slots in), :mod:`~bumperlab.drive.loop` (the frames),
:mod:`~bumperlab.drive.player` (``drive.html``) and
:mod:`~bumperlab.drive.output` (``bumperlab drive``). Beside ``pipeline``:
it uses the sensors, the bumper and the rig's geometry; no stage imports it.
"""

from bumperlab.drive.loop import DRIVE_SCHEMA, DriveRun, drive
from bumperlab.drive.output import run_drive

__all__ = ["DRIVE_SCHEMA", "DriveRun", "drive", "run_drive"]

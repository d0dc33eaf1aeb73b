"""The pieces every scenario model shares: the strict base, key types, limits.

The allowed textures, the registries of presets, rig models, evaluation
models and stereo methods (read when a scenario is validated, so a
registered name is a valid value), and the limits that bound
what a stage can run (:data:`FLOOR_MARGIN_M`, :data:`MAX_RAYS_PER_CAST`,
:data:`MAX_MOUNT_OFFSET_M`).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field
from pydantic_core import PydanticCustomError

from bumperlab.geometry import grid_side
from bumperlab.registry import ENVIRONMENT_PRESETS, Registry

#: The preset names (the registry: a registered preset is valid too).
PRESETS = ENVIRONMENT_PRESETS
WALL_TEXTURES = ("brick", "gravel", "grass", "concrete", "plain", "none")
FLOOR_TEXTURES = ("concrete", "tiles", "plain")

#: Points up to this height above the fitted floor are taken as floor and
#: removed (:mod:`bumperlab.bumper.floor`), metres. Defined here, the lowest
#: stage, because it bounds ``vehicle.height_m``: the detection volume spans
#: from this margin up to the vehicle's height, so the vehicle must be taller.
FLOOR_MARGIN_M = 0.05

#: Most rays one sensor casts at once: one camera image (pixels x
#: ``rays_per_pixel``), one TOF frame (pixels x ``subrays``), one lidar scan
#: (beams x ``subrays``). They are held in memory together, up to ~250 bytes
#: a ray (the TOF's peak), so ~4 GB at this cap; 2**24 is also one ray per
#: pixel of the largest image (4096 x 4096).
MAX_RAYS_PER_CAST = 2**24

#: The stereo matchers search from this distance, metres, to the nearest of
#: interest (then keep what lies within ``max_distance_m``: a far wall outside
#: the search would match a repeated structure inside it and land as a
#: phantom obstacle; it halves the phantoms on the rendered workshop), and
#: they search at most :data:`MAX_DISPARITIES` disparities. Defined here, below
#: the stereo stage, because together they bound a stereo sensor's keys.
SEARCH_MAX_DISTANCE_M = 100.0
MAX_DISPARITIES = 512

#: Most the sensor mounts may lie from the vehicle origin along x and y,
#: metres: a sensor sits on the truck (``vehicle.width_m`` <= 10 m).
MAX_MOUNT_OFFSET_M = 10.0


class _Strict(BaseModel):
    """Unknown keys, wrong types, NaN and infinity are refused (module notes)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


def _list_as_tuple(value):
    # YAML reads a sequence as a list; strict mode takes only a tuple for a
    # tuple key, so a list is turned into one here and its items still
    # validated strictly (anything else, e.g. a YAML set, stays refused).
    return tuple(value) if isinstance(value, list) else value


def _odd(value: int | None) -> int | None:
    if value is not None and value % 2 == 0:
        raise ValueError("must be odd")
    return value


def _square(value: int) -> int:
    # samples are laid on a k x k stratified grid (bumperlab.geometry.grid_side)
    if grid_side(value) is None:
        raise ValueError("must be a square number: 1, 4, 9, 16, 25, ...")
    return value


PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


def _upto(hi: float, *, zero: bool = False):
    """The type of a number key in (0, hi], or [0, hi] with ``zero``.

    Every number key has an upper bound that a truck's sensor or a truck
    could have, so that no quantity derived from it (a stopping distance, a
    frame period, a ray count) overflows or exhausts memory.
    """
    return Annotated[float, Field(ge=0, le=hi) if zero else Field(gt=0, le=hi)]


#: A distance between two cameras (or a camera and a projector) on the truck.
Baseline = Annotated[float, Field(gt=0, le=MAX_MOUNT_OFFSET_M)]
MountOffset = Annotated[float, Field(ge=-MAX_MOUNT_OFFSET_M, le=MAX_MOUNT_OFFSET_M)]
SquareCount = Annotated[int, AfterValidator(_square)]


def _resolution(min_px: int):
    """The type of a ``resolution`` key: (width, height) pixels, each in [min_px, 4096]."""
    side = Annotated[int, Field(ge=min_px, le=4096)]
    return Annotated[tuple[side, side], BeforeValidator(_list_as_tuple)]


#: Farthest ``environment.drop_off_m``, metres: every preset's floor reaches
#: beyond it (the workshop's ends at 12 m).
DROP_OFF_MAX_M = 10.0


def _one_of(names) -> str:
    # pydantic's wording of a Literal's values, so the loader words both alike
    quoted = [repr(n) for n in names]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def registered(registry: Registry):
    """The type of a text key whose value must be a name of ``registry``.

    The names are read when a value is validated, not when the model is
    built: a name registered later (a plugin, a test) is valid too.

    Parameters
    ----------
    registry : Registry
        E.g. :data:`STEREO_METHODS`.

    Returns
    -------
    type
        ``str`` with a validator; a name not registered is a ``literal_error``
        listing the registered ones.
    """
    def check(name: str) -> str:
        if name not in registry:
            raise PydanticCustomError("literal_error", "Input should be {expected}",
                                      {"expected": _one_of(registry.names())})
        return name

    return Annotated[str, AfterValidator(check)]

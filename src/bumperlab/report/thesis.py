"""The thesis' own numbers (SPEC §8, Tables 3.1–3.4): the anchor to beat.

Mean over three scenes, per object A–F. Only 3 m and 5 m were tabulated.
"""

OBJECTS = ("A", "B", "C", "D", "E", "F")

#: (metric, distance_m) -> sensor -> six values for A..F
THESIS_TABLES = {
    ("tpr", 3.0): {"kinect": (.83, .50, .25, .03, 0, 0), "tof": (.90, .28, .29, .07, 0, 0),
                   "trinocular": (.43, .61, .21, .35, .20, .32)},
    ("fpr", 3.0): {"kinect": (.33, .22, 0, .16, 0, 0), "tof": (.03, .11, 0, 0, 0, 0),
                   "trinocular": (.37, .34, .17, .38, .28, .19)},
    ("tpr", 5.0): {"kinect": (.03, .17, 0, 0, 0, 0), "tof": (.60, .11, .21, .06, .05, 0),
                   "trinocular": (.73, .72, .40, .59, .25, .51)},
    ("fpr", 5.0): {"kinect": (.13, .22, 0, .06, 0, 0), "tof": (.30, .22, 0, .13, 0, 0),
                   "trinocular": (.50, .33, .17, .18, .10, .14)},
}


def thesis_value(metric: str, distance_m: float, sensor_kind: str, obj: str):
    """The thesis' mean value, or None where it has none (7 m, other items).

    Parameters
    ----------
    metric : {"tpr", "fpr"}
    distance_m : float
        Metres; the thesis tabulates 3 and 5 m only.
    sensor_kind : str
        ``"kinect"``, ``"tof"`` or ``"trinocular"`` (others have none).
    obj : str
        Item letter, one of :data:`OBJECTS` (A–F).

    Returns
    -------
    float or None
        The value of :data:`THESIS_TABLES`, a rate in [0, 1].
    """
    table = THESIS_TABLES.get((metric, float(distance_m)), {}).get(sensor_kind)
    if table is None or obj not in OBJECTS:
        return None
    return table[OBJECTS.index(obj)]

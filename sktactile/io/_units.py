"""Units of Tekscan exports: lengths, areas, pressures and forces (tables, lookups)."""

import re

# length unit token -> millimetres
LENGTH_MM = {
    "mm": 1.0,
    "millimeter": 1.0,
    "millimeters": 1.0,
    "milimeters": 1.0,  # spelling seen in exports
    "cm": 10.0,
    "centimeter": 10.0,
    "centimeters": 10.0,
    "m": 1000.0,
    "meter": 1000.0,
    "meters": 1000.0,
    "in": 25.4,
    "inch": 25.4,
    "inches": 25.4,
}
# area unit token -> square millimetres ("cm2", "cm^2", "sq_cm", "sq_inches", ...)
def _area_table():
    table = {}
    for mm, spellings in ((1.0, ("mm", "millimeter", "millimeters")),
                          (10.0, ("cm", "centimeter", "centimeters")),
                          (1000.0, ("m", "meter", "meters")),
                          (25.4, ("in", "inch", "inches"))):
        for s in spellings:
            for form in (f"{s}2", f"{s}^2", f"{s}\u00b2", f"sq_{s}", f"sq{s}", f"sq.{s}",
                         f"square_{s}"):
                table[form] = mm * mm
    return table


AREA_MM2 = _area_table()
# pressure unit token (lower case, spaces removed) -> pascals
PRESSURE_PA = {
    "pa": 1.0,
    "kpa": 1e3,
    "mpa": 1e6,
    "bar": 1e5,
    "mbar": 1e2,
    "psi": 6894.757293168361,
    "mmhg": 133.322387415,
    "inhg": 3386.389,
    "atm": 101325.0,
    "n/m2": 1.0,
    "n/m^2": 1.0,
    "n/cm2": 1e4,
    "n/cm^2": 1e4,
    "n/mm2": 1e6,
    "n/mm^2": 1e6,
    "kg/cm2": 98066.5,
    "kg/cm^2": 98066.5,
    "kgf/cm2": 98066.5,
    "kgf/cm^2": 98066.5,
    "g/cm2": 98.0665,
    "g/cm^2": 98.0665,
    "gf/cm2": 98.0665,
    "gf/cm^2": 98.0665,
}
# force unit token -> newtons (a force export gives the force on each sensel)
FORCE_N = {
    "n": 1.0,
    "newton": 1.0,
    "newtons": 1.0,
    "kn": 1e3,
    "lbf": 4.4482216152605,
    "lb": 4.4482216152605,
    "lbs": 4.4482216152605,
    "kgf": 9.80665,
    "kg": 9.80665,
    "gf": 9.80665e-3,
    "g": 9.80665e-3,
}
# tokens of uncalibrated exports
RAW_UNITS = ("raw", "counts", "count", "digital", "none", "")


def _key(units):
    return re.sub(r"\s+", "", str(units)).lower()


def unit_kind(units):
    """Kind of an export's ``UNITS``: ``"raw"``, ``"pressure"``, ``"force"`` or ``"unknown"``.

    Case and spaces are ignored (``KPa``, ``kpa``, ``N / cm2``); a missing unit (``None``)
    is ``"raw"``.

    Examples
    --------
    >>> from sktactile.io._units import unit_kind
    >>> unit_kind("KPa"), unit_kind("raw"), unit_kind("lbf"), unit_kind("furlong")
    ('pressure', 'raw', 'force', 'unknown')
    """
    if units is None:
        return "raw"
    k = _key(units)
    if k in RAW_UNITS:
        return "raw"
    if k in PRESSURE_PA:
        return "pressure"
    if k in FORCE_N:
        return "force"
    return "unknown"


def newtons_per_unit(units, sensel_area_mm2):
    """Force (N) on one sensel of one unit of a pressure or force export; NaN otherwise.

    Parameters
    ----------
    units : str or None
        The export's ``UNITS``.
    sensel_area_mm2 : float
        Area of one sensel (mm²), needed for pressures (NaN: unknown).

    Returns
    -------
    factor : float
        ``pressure_in_pa * area_in_m2`` for a pressure unit, the unit's newtons for a force
        unit, NaN for raw counts, unknown units, or a pressure without an area.

    Examples
    --------
    >>> from sktactile.io._units import newtons_per_unit
    >>> round(newtons_per_unit("kPa", 25.0), 6)  # 1 kPa on 25 mm² = 0.025 N
    0.025
    """
    kind = unit_kind(units)
    if kind == "pressure":
        return PRESSURE_PA[_key(units)] * float(sensel_area_mm2) * 1e-6
    if kind == "force":
        return FORCE_N[_key(units)]
    return float("nan")

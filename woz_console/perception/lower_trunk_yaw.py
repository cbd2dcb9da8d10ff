"""Whether the lower trunk takes its pelvis band's yaw: the band weighed against the trunk's own fit (EllipsoidConfig.pelvis_*).

docs/nisa_definitions.md measures a trunk's yaw by its frontal plane "or the shoulder / hip
line". Below the lower trunk (paper II-F: waist to hips) the lower body's top band, the hips,
is measured by the same front profile (trunk_facing), row by row between its own contour
points; on held frames it reads the lower trunk's yaw within ~0.4 deg where it measured
(ellipsoid_config, pelvis_visible_agree_deg). Its own failure is a turned pelvis (past the
profile's small-yaw model, 25-40 deg) read small, 3-15 deg. The trunk's own fit fails the other
way: a few degrees to tens of degrees off where arms hide its flanks or the segmentation gives
it arm pixels. These rules take the band when it cannot be the first failure.
"""

from __future__ import annotations

from typing import Callable

from woz_console.perception.ellipsoid_config import EllipsoidConfig
from woz_console.perception.trunk_facing import FacingEstimate, FacingFailure


def band_choice(band: FacingEstimate | FacingFailure, n_band: int, fit_yaw_deg: float, *, hidden: bool,
                agree_deg: float | None, own_profile: Callable[[], FacingEstimate | FacingFailure],
                midline_band: Callable[[], FacingEstimate | FacingFailure] | None,
                config: EllipsoidConfig) -> tuple[FacingEstimate, str] | None:
    """The band estimate the lower trunk takes its yaw from and why (a note), or None: it keeps its own fit.

    band, n_band: pelvis_band_yaw's estimate and the band's image rows.
    fit_yaw_deg: the trunk's own fitted yaw (moments and front profile).
    hidden: arms hide an end of most of the trunk's rows (its own fit is then unreliable).
    agree_deg: how near the fit a band must read when it measured at least
        pelvis_fit_min_row_share of its rows (None: that rule is off).
    own_profile: the trunk's own front profile, measured whatever its moments read.
    midline_band: the band with its hidden rows bisected at the trunk's midline
        (EllipsoidConfig.pelvis_midline_band), for a visible trunk whose band measured too few.
    Both are called only when needed (each costs a profile fit).
    """
    def enough(est: FacingEstimate | FacingFailure) -> bool:
        return bool(est) and est.n_rows >= config.pelvis_fit_min_row_share * n_band

    def near_fit(est: FacingEstimate) -> bool:
        return agree_deg is not None and abs(est.yaw_deg - fit_yaw_deg) <= agree_deg

    if band and hidden and band.n_rows >= config.pelvis_min_row_share * n_band:
        return band, "arms hide the ends of most of its own rows"
    if enough(band) and near_fit(band):
        return band, f"its own fit agrees ({fit_yaw_deg:.1f} deg)"
    if midline_band is not None and not hidden and config.pelvis_midline_band and n_band > 0 and not enough(band):
        # hands on the hips hide the band's ends, not its middle (an arm in front of the trunk,
        # hidden, lies across the band's middle too: there the midline is not seen)
        bisected = midline_band()
        if enough(bisected) and near_fit(bisected):
            return bisected, f"its rows bisected at the trunk's midline; its own fit agrees ({fit_yaw_deg:.1f} deg)"
    if not band or config.pelvis_agree_deg is None:
        return None
    own = own_profile()
    if own and abs(own.yaw_deg - band.yaw_deg) <= config.pelvis_agree_deg:
        return band, f"its own {own.n_rows} rows' profile agrees ({own.yaw_deg:.1f} deg)"
    return None

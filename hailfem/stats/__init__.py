"""Design statistics of many fields: peak-force laws, exceedance, convergence."""

from hailfem.stats.lognormal import (
    LognormalFit,
    PaperFit,
    fit_lognormal,
    fit_paper_form,
    lognormal_exceedance,
    paper_form_density,
)

__all__ = [
    "LognormalFit",
    "PaperFit",
    "fit_lognormal",
    "fit_paper_form",
    "lognormal_exceedance",
    "paper_form_density",
]

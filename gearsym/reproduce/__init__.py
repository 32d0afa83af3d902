"""``gearsym reproduce``: the paper's studies, done as a referee would.

Every study of the paper (Figs. 3-10 and the conclusions of the abstract and section 4) is
simulated with RK4 in C on four models side by side — the printed equations (``gear4-paper``),
Lagrange's equations under the paper's constraint (``gear4``), and the two models that rotate
(``gear4-torsional``, ``gear6``). Each conclusion is split into parts "A > B", each judged
"holds", "does not hold" or "inconclusive" against the spread of its recomputations under
numerical choices it should not depend on and against a measured numerical floor
(:mod:`.verdicts`). Next to each, what the paper itself reports (:mod:`.paper_claims`).

Modules: :mod:`.settings` (baseline and alternative choices, the step rule), :mod:`.runner`
(ensembles, spectra, floors), :mod:`.studies` (the measures), :mod:`.verdicts` (the rule),
:mod:`.figures`, :mod:`.report`, :mod:`.pipeline` (:func:`reproduce`).
"""

from __future__ import annotations

from .paper_claims import CLAIMS, PaperClaim
from .pipeline import STAGES, Reproduction, reproduce
from .settings import ROTATING, VARIANTS, Choice, Settings
from .studies import STUDIES, Conclusion
from .verdicts import FAILS, HOLDS, INCONCLUSIVE, Measured, Part, combine, measured

__all__ = ["CLAIMS", "FAILS", "HOLDS", "INCONCLUSIVE", "ROTATING", "STAGES", "STUDIES",
           "VARIANTS", "Choice", "Conclusion", "Measured", "PaperClaim", "Part", "Reproduction",
           "Settings", "combine", "measured", "reproduce"]

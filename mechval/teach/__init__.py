"""A lesson on integrator error, computed from real mechval runs of the pendulum (and, for
10⁴ periods and the stability limits, the four updates written out in plain Python on the
linear oscillator, where each is a linear map whose determinant and eigenvalues are computed).

Each part of the lesson is a study (a dataclass of measured data, computed by one
function from runs through :func:`mechval.runner.execute`), a drawing of it (a
matplotlib figure, never through pyplot) and a caption whose every number is taken
from the study. ``mechval teach`` writes the parts as a report page (HTML, Markdown,
PNGs); :func:`notebook` writes the same parts, with the same prose, as a Jupyter
notebook that calls these functions (docs/integrator_error.ipynb).

Units: g = l = 1 (and m = 1), so that the pendulum's energy is H = p²/2 − cos q with
q = θ and p = θ̇, its small-swing angular frequency is 1 rad/s and the period of
small swings is 2π s.

One module per study, each with its dataclass, its study function, its drawings, its
captions and its :class:`~mechval.teach.common.Part` (``PART``): :mod:`.orders`,
:mod:`.energy_drift`, :mod:`.long_time`, :mod:`.growth`, :mod:`.stability`,
:mod:`.portrait`, :mod:`.period`, :mod:`.engines`. What they share is in :mod:`.common`
(units, runs, energies, figure layout) and :mod:`.oscillator` (the four updates written out);
:mod:`.lesson` assembles the parts into pages, :mod:`.exercise_set` and :mod:`.jupyter` add the
exercises and the notebook. Every public name is re-exported here: the notebook and the
lesson's users call ``teach.<name>``.
"""

# The imports below are the package's interface (the notebook calls teach.<name>), not unused.
# ruff: noqa: F401
from mechval.engines.textbook import METHODS
from mechval.sweep import fit_orders
from mechval.teach.common import (
    COLOURS,
    NAMES,
    UNITS,
    Part,
    energy,
    exact_motion,
    exact_period,
    fitted_slope,
    modified_energy,
    png,
    run,
    swing_means,
    textbook,
    whole_steps,
)
from mechval.teach.energy_drift import (
    EnergyStudy,
    draw_energy_growth,
    draw_modified_energy,
    energy_growth_caption,
    energy_study,
    modified_energy_caption,
)
from mechval.teach.engines import (
    BULLET,
    COMPOUND_METHOD,
    ENGINE_RUNS,
    EXACT_ZERO,
    MUJOCO_EULER,
    MUJOCO_RK4,
    PYMUNK,
    EngineStudy,
    draw_engines,
    engine_study,
    engine_table,
    engines_caption,
    identical_steps,
)
from mechval.teach.exercise_set import EXERCISE_CHECK, EXERCISES, exercise_section, exercises
from mechval.teach.growth import (
    GROWTH_STEPS,
    GrowthStudy,
    draw_growth,
    growth_caption,
    growth_study,
)
from mechval.teach.jupyter import (
    CODE_CHECK,
    check_notebook_path,
    notebook,
    notebook_text,
    show,
    show_table,
    write_notebook,
)
from mechval.teach.lesson import INTRO, INTRO_TITLE, PARTS, TITLE, sections, write_lesson
from mechval.teach.long_time import (
    ESCAPE,
    LongTimeStudy,
    draw_long_time,
    long_time_caption,
    long_time_study,
)
from mechval.teach.orders import (
    SUPERSCRIPTS,
    TARGET,
    TEXTBOOK_ORDER,
    OrderStudy,
    cost_of,
    draw_orders,
    draw_work_precision,
    evaluations,
    order_study,
    orders_caption,
    work_precision_caption,
)
from mechval.teach.oscillator import (
    EVALUATIONS,
    STEPS,
    explicit_euler_step,
    growth_per_step,
    leapfrog_step,
    oscillate,
    rk4_step,
    spring,
    stability_limit,
    step_matrix,
    symplectic_euler_step,
)
from mechval.teach.period import PeriodStudy, draw_periods, period_study, periods_caption
from mechval.teach.portrait import PortraitStudy, draw_portrait, portrait_caption, portrait_study
from mechval.teach.stability import (
    MARGIN,
    StabilityStudy,
    draw_stability,
    stability_caption,
    stability_study,
)

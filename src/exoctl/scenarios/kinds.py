"""The registry of scenario kinds: each kind's runner, by the name of `scenario.kind`.

It sits above both modules of runners (runners.py, and admittance_experiments.py, which builds on
runners.py), so that neither imports the other back.
"""

from exoctl.scenarios.admittance_experiments import run_matched, run_steady, run_tuning
from exoctl.scenarios.runners import run_exoul7_admittance, run_exoul7_regulation, run_lexos

RUNNERS = {
    "lexos": run_lexos,
    "exoul7-admittance": run_exoul7_admittance,
    "exoul7-admittance-steady": run_steady,
    "exoul7-admittance-tuning": run_tuning,
    "exoul7-admittance-matched": run_matched,
    "exoul7-regulation": run_exoul7_regulation,
}

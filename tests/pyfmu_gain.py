"""Source of the third-party FMU the tests build with pythonfmu (copied into a temp dir).

y = k * x at the end of each step, z integrates x (explicit Euler, exact for piecewise-constant x).
`fail_after`: do_step reports failure from that communication time on (a run that fails midway).
Outputs with names that are not identifiers, or that collide with the runner's time key or with
what Python/genpy reserve (`der(z)` = x, `t` = time at the end of the step, `self` = y,
`serialize` = k, `class` = 2 z), check that logging keeps FMI names intact.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Gain(Fmi2Slave):
    author = "dipc validation suite"
    description = "y = k*x; z' = x; fails from t >= fail_after"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.k = 2.0
        self.fail_after = 1e9
        self.y = 0.0
        self.z = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Real("fail_after", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.register_variable(Real("z", causality=Fmi2Causality.output))
        self.time_after = 0.0
        awkward = {
            "der(z)": lambda: self.x,
            "t": lambda: self.time_after,
            "self": lambda: self.y,
            "serialize": lambda: self.k,
            "class": lambda: 2.0 * self.z,
        }
        for name, get in awkward.items():
            self.register_variable(Real(name, causality=Fmi2Causality.output, getter=get))

    def do_step(self, current_time, step_size):
        if current_time >= self.fail_after - 1e-12:
            return False
        self.z += self.x * step_size
        self.y = self.k * self.x
        self.time_after = current_time + step_size
        return True

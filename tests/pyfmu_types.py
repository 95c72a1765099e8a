"""Source of the typed third-party FMU the tests build with pythonfmu (copied into a temp dir).

Inputs `n` (Integer), `flag` (Boolean), `word` (String), `x` (Real); parameters `offset` (Integer,
tunable), `negate` (Boolean, fixed), `suffix` (String, fixed). With `n`, `flag`, `word`, `x` the
inputs held during a step, its end sets:

    steps    Integer  steps done (0 at t_0, k at t_k)
    total    Integer  sum over the steps done of n + offset
    flag_out Boolean  flag XOR negate (NOT flag when negate is true)
    echo     String   word + suffix
    status   String   f"{steps}:{total}:{flag_out}" ("T"/"F"), so a String that changes every step
    y        Real     x * (n + offset) if flag else -x

The outputs that need no step (`flag_out`, `echo`, `status`, `y`) are also computed when leaving
initialization mode, so the row at t_0 shows the inputs set during initialization. No output other
than `echo` and `status` depends on `word`: fmpy's `simulate_fmu` cannot drive a String input over
time, so its run holds `word` constant and still reproduces every non-String output.
"""

from pythonfmu import (Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real,
                       String)

INPUT = Fmi2Causality.input
OUTPUT = Fmi2Causality.output
PARAMETER = Fmi2Causality.parameter
DISCRETE = Fmi2Variability.discrete


class Types(Fmi2Slave):
    author = "dipc validation suite"
    description = "Integer, Boolean and String inputs, parameters and outputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # modelDescription start values: pythonfmu reads them from these attributes at build time.
        self.n = 0
        self.flag = False
        self.word = "start"
        self.x = 0.0
        self.offset = 0
        self.negate = False
        self.suffix = "!"
        self.steps = 0
        self.total = 0
        self.flag_out = False
        self.echo = ""
        self.status = ""
        self.y = 0.0
        # FMI 2.0 allows only Real variables to be continuous, so the others say `discrete`.
        self.register_variable(Integer("n", causality=INPUT, variability=DISCRETE))
        self.register_variable(Boolean("flag", causality=INPUT, variability=DISCRETE))
        self.register_variable(String("word", causality=INPUT, variability=DISCRETE))
        self.register_variable(Real("x", causality=INPUT))
        self.register_variable(Integer("offset", causality=PARAMETER,
                                       variability=Fmi2Variability.tunable))
        self.register_variable(Boolean("negate", causality=PARAMETER,
                                       variability=Fmi2Variability.fixed))
        self.register_variable(String("suffix", causality=PARAMETER,
                                      variability=Fmi2Variability.fixed))
        for name in ["steps", "total"]:
            self.register_variable(Integer(name, causality=OUTPUT, variability=DISCRETE))
        self.register_variable(Boolean("flag_out", causality=OUTPUT, variability=DISCRETE))
        for name in ["echo", "status"]:
            self.register_variable(String(name, causality=OUTPUT, variability=DISCRETE))
        self.register_variable(Real("y", causality=OUTPUT))

    def _update(self):
        self.flag_out = self.flag != self.negate
        self.echo = self.word + self.suffix
        self.status = f"{self.steps}:{self.total}:{'T' if self.flag_out else 'F'}"
        self.y = self.x * (self.n + self.offset) if self.flag else -self.x

    def exit_initialization_mode(self):
        self._update()

    def do_step(self, current_time, step_size):
        self.steps += 1
        self.total += self.n + self.offset
        self._update()
        return True

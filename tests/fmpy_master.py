"""A second co-simulation master, on fmpy's `FMU2Slave`, that executes a resolved `dipc` plan.

It follows docs/master-algorithm.md step by step, written from that page (not from the Rust code):
the same FMI call order, the same communication grid `t_k = start + k*h`, the same held values,
events and stimuli. Deterministic stimuli are computed here from their definition in
`plan/src/lib.rs`; random samples (noisy connections, noise stimuli) are regenerated from the
reference implementation in the appendix of docs/stimuli.md (`noise_ref`), not read from the
runner's output. `Result.samples` keeps the stimulus part of every stimulated or noisy target
(what the runner logs as `<variable>.value` on `/stimulus/<instance>`), for comparison.
"""

from __future__ import annotations

import csv
import math
import shutil
import sys
import tempfile
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2LastSuccessfulTime, fmi2Terminated

from noise_ref import plan_noise

# Same edge tolerance as documented for step and pulse signals: a communication point within 1e-9 s
# of an edge counts as being on or after it.
EDGE = 1e-9


def grid(start: float, stop: float, h: float) -> tuple[int, float]:
    """(n, t_n) of docs/master-algorithm.md "Time grid": n whole steps when start + n·h is
    stop within τ = max(1e-9·h plus 8 ulps of the largest time, 1e-9 of the time); otherwise
    the whole steps that end before stop (by more than τ) and one shorter step to t_n = stop."""
    steps = (stop - start) / h
    n = round(steps)
    whole = start + n * h
    tol = max(1e-9 * h + 8.0 * sys.float_info.epsilon * max(abs(start), abs(stop)),
              1e-9 * max(abs(whole), abs(stop)))  # fmpy's isclose of the time itself
    if n >= 1 and abs(whole - stop) <= tol:
        return n, whole
    whole = max(math.floor(steps), 0)
    while whole > 0 and start + whole * h >= stop - tol:
        whole -= 1
    return whole + 1, stop


def signal_value(sig: dict, t: float) -> float:
    """Deterministic plan signal at time t (plan/src/lib.rs `Signal`); noise is not handled here."""
    kind = sig["kind"]
    if kind == "constant":
        return float(sig["value"])
    if kind == "step":
        return float(sig["before"] if t < sig["time"] - EDGE else sig["after"])
    if kind == "ramp":
        start, slope, stop = sig["start"], sig["slope"], sig.get("stop")
        if t <= start:
            return 0.0
        end = t if stop is None else min(t, stop)
        return slope * (end - start)
    if kind == "sine":
        return sig.get("offset", 0.0) + sig["amplitude"] * math.sin(
            2.0 * math.pi * sig["freq_hz"] * t + sig.get("phase", 0.0)
        )
    if kind == "pulse_train":
        since = t - sig.get("start", 0.0)
        if since < -EDGE:
            return 0.0
        period = sig.get("period")  # absent: one pulse
        phase = since if period is None else since - math.floor((since + EDGE) / period) * period
        return float(sig["amplitude"]) if phase < sig["width"] - EDGE else 0.0
    if kind == "table":
        times, values = _table(sig["file"], sig["column"])
        if "unit" in sig:  # the cells in another unit: the map the plan carries, per cell
            u = sig["unit"]
            values = [v * u["scale"] + u.get("offset", 0.0) for v in values]
        i = max((j for j, tj in enumerate(times) if tj <= t + EDGE), default=0)
        if i == len(times) - 1 or t <= times[0] or sig.get("interpolation", "linear") == "hold":
            return values[i]
        t0, t1, v0, v1 = times[i], times[i + 1], values[i], values[i + 1]
        if t <= t0:
            return v0
        w0 = (t1 - t) / (t1 - t0)
        return w0 * v0 + (1.0 - w0) * v1
    raise ValueError(f"signal kind {kind!r} has no deterministic value")


_TABLES: dict = {}


def _table(path: str, column: str) -> tuple[list[float], list[float]]:
    """A `table` signal's CSV (docs/stimuli.md, "Tables"): header row, time in the first column."""
    if (path, column) not in _TABLES:
        with open(path, newline="") as f:
            rows = [[c.strip() for c in r] for r in csv.reader(f)]
        j = rows[0].index(column, 1)
        cell = {"true": 1.0, "false": 0.0}  # docs/stimuli.md: Boolean cells, any case
        _TABLES[(path, column)] = ([float(r[0]) for r in rows[1:]],
                                   [cell[r[j].lower()] if r[j].lower() in cell else float(r[j])
                                    for r in rows[1:]])
    return _TABLES[(path, column)]


def event_points(ev: dict, start: float, h: float, n: int, last: float | None = None) -> list[int]:
    """Communication-point indices of one event: k = round((tau - start) / h), tau < stop; a
    time at the last point t_n (`last`, default start + n·h) is n even after a shorter final
    step (docs/master-algorithm.md, "Time grid")."""
    stop = start + n * h if last is None else last
    when = ev["when"]
    if "at" in when:
        taus = list(when["at"])
    else:
        first, period = when["every"]["first"], when["every"]["period"]
        taus, j = [], 0
        while first + j * period < stop - 1e-9 * h:
            taus.append(first + j * period)
            j += 1
    return [n if abs(tau - stop) <= 1e-9 * h else int(math.floor((tau - start) / h + 0.5))
            for tau in taus]


def _set_typed(fmu: FMU2Slave, variables: dict, values: dict) -> None:
    """One fmi2Set* call per base type (enumerations as Integer), in the order given."""
    groups: dict[str, tuple[list, list]] = {}
    for name, val in values.items():
        var = variables[name]
        kind = "Integer" if var.type == "Enumeration" else var.type
        vrs, vals = groups.setdefault(kind, ([], []))
        vrs.append(var.valueReference)
        vals.append(val)
    for kind, (vrs, vals) in groups.items():
        if kind == "Real":
            fmu.setReal(vrs, [float(v) for v in vals])
        elif kind == "Integer":
            fmu.setInteger(vrs, [int(v) for v in vals])
        elif kind == "Boolean":
            fmu.setBoolean(vrs, [bool(v) for v in vals])
        else:
            fmu.setString(vrs, [str(v) for v in vals])


def _get_typed(fmu: FMU2Slave, variables: dict, names: list) -> dict:
    """Values of `names` by one fmi2Get* call per base type: Real/Integer/Boolean as numbers,
    String as `str`."""
    groups: dict[str, list] = {}
    for name in names:
        var = variables[name]
        groups.setdefault("Integer" if var.type == "Enumeration" else var.type, []).append(name)
    out = {}
    for kind, group in groups.items():
        vrs = [variables[nm].valueReference for nm in group]
        if kind == "Real":
            vals = fmu.getReal(vrs)
        elif kind == "Integer":
            vals = fmu.getInteger(vrs)
        elif kind == "Boolean":
            vals = [float(bool(v)) for v in fmu.getBoolean(vrs)]
        else:
            vals = [v.decode() if isinstance(v, bytes) else v for v in fmu.getString(vrs)]
        out.update(zip(group, vals))
    return out


def _value_of(v: dict):
    (tag, val), = v.items()
    return tag, val


def _event_value(v):
    """An event's value (plan/src/lib.rs `Event::value`): a Real as a plain number, other types
    tagged like assignments; Booleans as 0/1, as the held values of numeric targets are kept."""
    if isinstance(v, dict):
        tag, val = _value_of(v)
        return float(val) if tag == "boolean" else val
    return float(v)


def _start_of(var):
    """A variable's modelDescription start as the master holds it: a number, or a str for a
    String (fmpy keeps start values as text)."""
    if var.start is None:
        return "" if var.type == "String" else 0.0
    if var.type == "String":
        return str(var.start)
    if var.type == "Boolean":
        return 1.0 if str(var.start).lower() in ("true", "1") else 0.0
    return float(var.start)


@dataclass
class _Inst:
    name: str
    md: object
    fmu: FMU2Slave
    unzip: str
    vars: dict
    # Real input targets of this instance that are not connection targets, in first-seen order
    free_inputs: list = field(default_factory=list)
    conn_inputs: list = field(default_factory=list)  # indices into plan connections
    needed: list = field(default_factory=list)  # variable names read after each step


@dataclass
class Result:
    """Values read at every communication point: `t[k]` and `values[(instance, var)][k]`."""

    t: np.ndarray
    values: dict[tuple[str, str], np.ndarray]
    applied: dict[tuple[str, str], np.ndarray]
    # stimulus/noise part of each stimulated or noisy target at points k = 0..n-1
    samples: dict[tuple[str, str], np.ndarray]


class PlanMaster:
    def __init__(self, plan: dict, run_name: str | None = None, extra_outputs=()):
        self.plan = plan
        runs = plan["runs"]
        self.run = next(r for r in runs if r["name"] == run_name) if run_name else runs[0]
        self.extra_outputs = list(extra_outputs)

    # --- plan helpers -------------------------------------------------------------------------
    def _targets(self):
        """Input targets in first-seen order: connections, stimuli, events."""
        seen = []
        for c in self.plan.get("connections", []):
            seen.append((c["to"]["instance"], c["to"]["variable"]))
        for s in self.plan.get("stimuli", []):
            seen.append((s["target"]["instance"], s["target"]["variable"]))
        for e in self.plan.get("events", []):
            seen.append((e["target"]["instance"], e["target"]["variable"]))
        out = []
        for t in seen:
            if t not in out:
                out.append(t)
        return out

    def run_all(self) -> Result:
        plan, run = self.plan, self.run
        sim = plan["simulation"]
        start, stop, h = sim["start"], sim["stop"], sim["step"]
        n, t_last = grid(start, stop, h)

        def point(k: int) -> float:
            return t_last if k >= n else start + k * h
        algorithm = sim.get("algorithm", "gauss_seidel")
        conns = plan.get("connections", [])
        stimuli = plan.get("stimuli", [])
        events = plan.get("events", [])
        assignments = list(plan.get("parameters", [])) + list(run.get("overrides", []))

        tmpdirs = []
        insts: dict[str, _Inst] = {}
        try:
            # 1. instantiate, declaration order
            for decl in plan["instances"]:
                md = read_model_description(decl["fmu"])
                unzip = extract(decl["fmu"], unzipdir=tempfile.mkdtemp(prefix="fmpy_master_"))
                tmpdirs.append(unzip)
                fmu = FMU2Slave(
                    guid=md.guid,
                    unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=decl["name"],
                )
                fmu.instantiate(visible=False, loggingOn=False)
                insts[decl["name"]] = _Inst(
                    decl["name"], md, fmu, unzip, {v.name: v for v in md.modelVariables}
                )

            targets = self._targets()
            connected = {(c["to"]["instance"], c["to"]["variable"]): i for i, c in enumerate(conns)}
            set_stim = {}
            add_stims: dict[tuple, list[int]] = {}
            for i, s in enumerate(stimuli):
                key = (s["target"]["instance"], s["target"]["variable"])
                if s.get("mode", "set") == "set":
                    set_stim[key] = i
                else:
                    add_stims.setdefault(key, []).append(i)
            # One generator per noise source (docs/stimuli.md): connections by their input,
            # noise stimuli by their target; each draws once per point, in order.
            conn_noise = {key: plan_noise(plan, run, "connection", conns[i]["to"], conns[i]["noise"])
                          for key, i in connected.items() if conns[i].get("noise")}
            stim_noise = {i: plan_noise(plan, run, "stimulus", s["target"], s["signal"])
                          for i, s in enumerate(stimuli) if s["signal"]["kind"] == "noise"}
            noisy = set(conn_noise)

            def stim_value(i: int, t: float) -> float:
                if i in stim_noise:
                    return next(stim_noise[i])
                return signal_value(stimuli[i]["signal"], t)

            for inst in insts.values():
                for tgt in targets:
                    if tgt[0] == inst.name and tgt not in connected:
                        inst.free_inputs.append(tgt[1])
                inst.conn_inputs = [i for i, c in enumerate(conns) if c["to"]["instance"] == inst.name]

            # Which outputs to read: logged ones (or all outputs), connection sources, metric signals.
            logged = [(v["instance"], v["variable"]) for v in plan["logging"].get("variables", [])]
            if not logged:
                logged = [
                    (i.name, v.name) for i in insts.values() for v in i.md.modelVariables
                    if v.causality == "output"
                ]
            wanted = list(logged)
            wanted += [(c["from"]["instance"], c["from"]["variable"]) for c in conns]
            wanted += [(m["signal"]["instance"], m["signal"]["variable"]) for m in plan.get("metrics", [])]
            wanted += self.extra_outputs
            for key in wanted:
                if key[1] not in insts[key[0]].needed:
                    insts[key[0]].needed.append(key[1])

            # held values: parameters/overrides assignments, else start, else 0
            held: dict[tuple, float] = {}
            for tgt in targets:
                v = insts[tgt[0]].vars[tgt[1]]
                held[tgt] = _start_of(v)
            for a in assignments:
                key = (a["target"]["instance"], a["target"]["variable"])
                if key in held:
                    tag, val = _value_of(a["value"])
                    held[key] = val if tag == "string" else float(val)

            due: dict[int, list[int]] = {}
            for ei, ev in enumerate(events):
                for k in event_points(ev, start, h, n, t_last):
                    if k < n:
                        due.setdefault(k, []).append(ei)
            for k in due:
                due[k].sort()

            # 2. parameters then overrides, one call each
            for a in assignments:
                inst = insts[a["target"]["instance"]]
                var = inst.vars[a["target"]["variable"]]
                tag, val = _value_of(a["value"])
                vr = [var.valueReference]
                if tag == "real":
                    inst.fmu.setReal(vr, [float(val)])
                elif tag == "integer":
                    inst.fmu.setInteger(vr, [int(val)])
                elif tag == "boolean":
                    inst.fmu.setBoolean(vr, [bool(val)])
                else:
                    inst.fmu.setString(vr, [str(val)])

            # 3-4.
            for inst in insts.values():
                inst.fmu.setupExperiment(tolerance=sim.get("tolerance"), startTime=start, stopTime=stop)
            for inst in insts.values():
                inst.fmu.enterInitializationMode()

            current: dict[tuple, float] = {}
            sample: dict[tuple, float] = {}  # random/stimulus part of each target at point k
            applied_log = {key: np.full(n + 1, np.nan,
                                        dtype=object if isinstance(held.get(key), str) else float)
                           for key in targets}
            stimulated = [key for key in targets if key in noisy or key in set_stim or key in add_stims]
            sample_log = {key: np.full(n, np.nan) for key in stimulated}

            def draw(k: int):
                t = point(k)
                for ei in due.get(k, []):
                    ev = events[ei]
                    key = (ev["target"]["instance"], ev["target"]["variable"])
                    value = _event_value(ev["value"])
                    held[key] = value if ev["action"] == "set" else held[key] + value
                for key in targets:
                    # the runner's order: connection noise or `set` stimulus, then each `add`
                    part = 0.0
                    if key in conn_noise:
                        part = next(conn_noise[key])
                    if key in set_stim:
                        part = stim_value(set_stim[key], t)
                    for i in add_stims.get(key, []):
                        part = part + stim_value(i, t)
                    sample[key] = part
                    if key in sample_log and k < n:
                        sample_log[key][k] = part

            def input_value(key, k) -> float:
                if key in connected:
                    c = conns[connected[key]]
                    src = (c["from"]["instance"], c["from"]["variable"])
                    u = c.get("gain", 1.0) * current[src] + c.get("offset", 0.0)
                    if key in noisy or key in add_stims:
                        u = u + sample[key]
                elif key in set_stim:
                    u = sample[key]
                else:
                    u = held[key] + sample[key] if key in add_stims else held[key]
                applied_log[key][k] = u
                return u

            def set_inputs(inst: _Inst, k: int, names):
                if not names:
                    return
                _set_typed(inst.fmu, inst.vars, {nm: input_value((inst.name, nm), k) for nm in names})

            def read(inst: _Inst):
                if not inst.needed:
                    return
                for nm, v in _get_typed(inst.fmu, inst.vars, inst.needed).items():
                    current[(inst.name, nm)] = v

            # 5. samples of point 0, events due at 0, free inputs
            draw(0)
            for inst in insts.values():
                set_inputs(inst, 0, inst.free_inputs)
            # 6. propagate connections
            order, passes = self._init_order(insts, conns)
            for _ in range(passes):
                for ci in order:
                    c = conns[ci]
                    src = insts[c["from"]["instance"]]
                    name = c["from"]["variable"]
                    current[(src.name, name)] = _get_typed(src.fmu, src.vars, [name])[name]
                    dst = insts[c["to"]["instance"]]
                    set_inputs(dst, 0, [c["to"]["variable"]])
            # 7-8.
            for inst in insts.values():
                inst.fmu.exitInitializationMode()
            values = {(i.name, nm): np.full(n + 1, np.nan,
                                            dtype=object if i.vars[nm].type == "String" else float)
                      for i in insts.values() for nm in i.needed}
            for inst in insts.values():
                read(inst)
            for key in values:
                values[key][0] = current[key]

            def do_step(inst: _Inst, t_k: float) -> bool | None:
                """fmi2DoStep; on fmi2Discard with fmi2Terminated (docs/master-algorithm.md, "Step
                statuses"): True if fmi2LastSuccessfulTime reached t_k + h (the step counts),
                False if not. None: the step was done normally."""
                try:
                    # The distance to the next point, not the plan's step (as dipc and fmpy).
                    inst.fmu.doStep(t_k, point(k + 1) - t_k, True)
                    return None
                except FMICallException as e:
                    if e.status != fmi2Discard or not inst.fmu.getBooleanStatus(fmi2Terminated):
                        raise
                    t_fmu = inst.fmu.getRealStatus(fmi2LastSuccessfulTime)
                    return abs(t_fmu - point(k + 1)) <= 1e-6 * h

            last = n
            for k in range(n):
                if k >= 1:
                    draw(k)
                t_k = point(k)
                ended = None
                if algorithm == "jacobi":
                    for inst in insts.values():
                        set_inputs(inst, k, inst.free_inputs + [conns[i]["to"]["variable"] for i in inst.conn_inputs])
                    for inst in insts.values():
                        done = do_step(inst, t_k)
                        ended = done if ended is None or done is False else ended
                        if done is False:
                            break
                    if ended is not False:
                        for inst in insts.values():
                            read(inst)
                else:
                    for inst in insts.values():
                        set_inputs(inst, k, inst.free_inputs + [conns[i]["to"]["variable"] for i in inst.conn_inputs])
                        done = do_step(inst, t_k)
                        ended = done if ended is None or done is False else ended
                        if done is False:
                            break
                        read(inst)
                if ended is False:
                    last = k
                    break
                for key in values:
                    values[key][k + 1] = current[key]
                if ended:
                    last = k + 1
                    break

            for inst in insts.values():
                inst.fmu.terminate()
            # A termination request ends the run at point `last` (n when none came).
            t = np.array([point(k) for k in range(last + 1)])
            values = {key: v[:last + 1] for key, v in values.items()}
            applied = {key: v[:last + 1] for key, v in applied_log.items()}
            samples = {key: v[:last + 1] for key, v in sample_log.items()}
            return Result(t=t, values=values, applied=applied, samples=samples)
        finally:
            for inst in insts.values():
                try:
                    inst.fmu.freeInstance()
                except Exception:  # noqa: BLE001 - best effort cleanup after a failed call
                    pass
            for d in tmpdirs:
                shutil.rmtree(d, ignore_errors=True)

    @staticmethod
    def _init_order(insts, conns):
        """Topological order from InitialUnknowns when every source is listed; else plan order xN."""
        deps = {}
        for ci, c in enumerate(conns):
            inst = insts[c["from"]["instance"]]
            unk = {u.variable.name: u for u in inst.md.initialUnknowns}
            u = unk.get(c["from"]["variable"])
            if u is None:
                return list(range(len(conns))), len(conns)
            if u.dependencies is None:  # depends on every input of its instance
                dep_inputs = {v.name for v in inst.md.modelVariables if v.causality == "input"}
            else:
                dep_inputs = {v.name for v in u.dependencies if v.causality == "input"}
            # connections whose target feeds this source must come first
            deps[ci] = [
                cj for cj, d in enumerate(conns)
                if d["to"]["instance"] == c["from"]["instance"] and d["to"]["variable"] in dep_inputs
            ]
        order, state = [], {}

        def visit(ci):
            if state.get(ci) == 2:
                return True
            if state.get(ci) == 1:
                return False
            state[ci] = 1
            for cj in deps[ci]:
                if not visit(cj):
                    return False
            state[ci] = 2
            order.append(ci)
            return True

        for ci in range(len(conns)):
            if not visit(ci):
                return list(range(len(conns))), len(conns)
        return order, 1

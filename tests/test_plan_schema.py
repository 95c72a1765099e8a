"""`dipc plan --json` output, and the plans this suite writes by hand, satisfy schemas/plan.schema.json
(checked with the independent `jsonschema` package), and the runner refuses what the schema refuses."""

from __future__ import annotations

import json

import jsonschema
import pytest

from conftest import ROOT, base_plan, ref, write_plan
from test_closed_loop import all_examples, closed_loop_plan
from test_single_fmu import controller_plan, plant_plan

SCHEMA = json.loads((ROOT / "schemas" / "plan.schema.json").read_text())


def validator():
    cls = jsonschema.validators.validator_for(SCHEMA)
    cls.check_schema(SCHEMA)
    return cls(SCHEMA)


@pytest.mark.parametrize("example", all_examples(),
                         ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_resolved_plan_of_each_example_satisfies_the_schema(example, dipc):
    errors = sorted(validator().iter_errors(dipc.plan(example)), key=str)
    assert not errors, "\n".join(f"{list(e.path)}: {e.message}" for e in errors[:10])


def test_the_suites_hand_written_plans_satisfy_the_schema(plant_fmu, controller_fmu):
    v = validator()
    for plan in [plant_plan(plant_fmu), controller_plan(controller_fmu, 2, 4),
                 closed_loop_plan(plant_fmu, controller_fmu, noise=True, algorithm="jacobi")]:
        errors = list(v.iter_errors(plan))
        assert not errors, f"{plan['name']}: {errors[0].message}"


def test_a_plan_the_schema_refuses_is_refused_by_the_runner(plant_fmu, dipc, tmp_path):
    plan = base_plan("bad", [("plant", plant_fmu)], stop=0.1)
    plan["stimuli"] = [{"target": ref("plant", "u"), "mode": "set",
                        "signal": {"kind": "sine", "amplitude": 1.0, "freq_hz": 1.0,
                                   "phase": 0.0, "offset": 0.0, "typo": 1}}]
    assert list(validator().iter_errors(plan)), "the schema should refuse an unknown field"
    proc = dipc.call("run", write_plan(tmp_path / "bad.json", plan), "--out", tmp_path / "o",
                     check=False)
    assert proc.returncode != 0
    assert "typo" in proc.stderr

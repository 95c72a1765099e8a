#!/usr/bin/env python3
"""Hot code of a callgrind run: how many distinct 64-byte instruction-cache lines the loop
executes (at least `threshold` times), per binary and per function, and how they fall on the
64 sets of a 32 KiB 8-way L1i (a set holding more than 8 hot lines misses on every pass).

Why: the runner's closed loop spans the master and two FMU libraries; when its hot code does not
fit the instruction cache, each step refetches it and the loop runs slower than its instruction
count says (docs/performance.md, "Session 7"). callgrind counts instructions, not misses; this
reads the per-instruction counts of

    valgrind --tool=callgrind --dump-instr=yes --compress-strings=no --compress-pos=no \
        --callgrind-out-file=OUT --toggle-collect='dipc_runner::master::run_instances*' \
        target/profiling/dipc-bench --child-plan PLAN.json --child-no-mcap

Usage: hot_code.py OUT [threshold]   (threshold: executions, e.g. half the run's steps)

callgrind writes addresses in absolute form only with --compress-pos=no, as above.
"""
import collections
import re
import sys


def hot_lines(path, threshold):
    """{(binary, line): executions} and {(binary, function): set of lines}, hot lines only."""
    ob = fn = None
    after_calls = False
    instr_col = ir_col = None  # from the `positions:` and `events:` headers
    count = collections.defaultdict(int)
    per_fn = collections.defaultdict(set)
    for line in open(path):
        if line.startswith("positions:"):
            positions = line.split()[1:]
            if "instr" not in positions:
                sys.exit("hot_code.py: run callgrind with --dump-instr=yes")
            instr_col = positions.index("instr")
        elif line.startswith("events:"):
            events = line.split()[1:]
            ir_col = len(positions) + events.index("Ir")
        elif line.startswith("ob="):
            ob = re.sub(r"/tmp/dipc-fmu-\w+/", "", line[3:].strip())
        elif line.startswith("fn="):
            fn = line[3:].strip()
        elif line.startswith("calls="):
            after_calls = True  # the next cost line is the call's inclusive cost
        elif line.startswith("0x"):
            if after_calls:
                after_calls = False
                continue
            fields = line.split()
            addr, ir = int(fields[instr_col], 16), int(fields[ir_col])
            key = (ob or "?", addr >> 6)
            count[key] = max(count[key], ir)
            if ir >= threshold:
                per_fn[(ob or "?", fn)].add(key[1])
    return {k: v for k, v in count.items() if v >= threshold}, per_fn


def main():
    path = sys.argv[1]
    threshold = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    hot, per_fn = hot_lines(path, threshold)
    if not hot:
        sys.exit(f"hot_code.py: no line executed {threshold} times (was collection on?)")
    print(f"{len(hot)} hot lines = {len(hot) * 64 / 1024:.1f} KiB")
    for ob, n in collections.Counter(k[0] for k in hot).most_common():
        print(f"  {n * 64 / 1024:6.1f} KiB  {ob}")
    for (ob, fn), lines in sorted(per_fn.items(), key=lambda kv: -len(kv[1]))[:25]:
        print(f"  {len(lines) * 64 / 1024:6.2f} KiB  {ob.split('/')[-1][:24]:24} {fn[:100]}")
    sets = collections.Counter(k[1] & 63 for k in hot)
    over = sum(max(0, n - 8) for n in sets.values())
    crowded = sum(1 for n in sets.values() if n > 8)
    print(f"L1i sets (32 KiB, 8-way): most lines in one set {max(sets.values())}, "
          f"{crowded} sets over 8, {over} lines beyond the ways")


if __name__ == "__main__":
    main()

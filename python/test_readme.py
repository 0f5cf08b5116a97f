#!/usr/bin/python3
"""The README's usage lines against the program's --help, and the defaults the CLI and Python
share (ctest python_readme): one spelling and one default everywhere.

- Every subcommand line in the README's "The command-line program" block names exactly the
  options `aerom SUB --help` lists (both ways), and where it gives choices (`--opt a|b|c`) they
  are the help's choices (`TEXT:{a,b,c}`, or a parenthesized list in the description).
- aerom.simulate and aerom.sensitivity default to what `aerom simulate` and `aerom sensitivity`
  default to (integrator, steps, rtol, atol, wrt).
- One table per name set: `aerom plan --algorithm`, `simulate --integrator` and `sensitivity --wrt`
  list what aerom.search_algorithm_names(), integrator_names() and sensitivity_wrt_names() give,
  and the case file's refusal of an unknown integrator or algorithm lists the same names.
Usage: test_readme.py AEROM_EXECUTABLE (AEROM_SOURCE_DIR and the build's python/ on PYTHONPATH)
"""
import os
import re
import subprocess
import sys

sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # checks.py, after the build's aerom
from checks import check, tally  # noqa: E402

import aerom  # noqa: E402

AEROM = sys.argv[1]
README = os.path.join(os.environ["AEROM_SOURCE_DIR"], "README.md")


def usage_lines():
    """{subcommand: the README's usage line, continuation lines joined}."""
    text = open(README, encoding="utf-8").read()
    block = text.split("## The command-line program", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    joined = re.sub(r"\\\n\s*", " ", block)
    out = {}
    for line in joined.splitlines():
        words = line.split()
        if len(words) >= 2 and words[0].endswith("aerom") and not words[1].startswith("-"):
            out[words[1]] = line
    return out


def help_options(sub):
    """{--option: set of choices or None} from `aerom SUB --help`."""
    h = subprocess.run([AEROM, sub, "--help"], capture_output=True, text=True).stdout
    opts = {}
    for line in h.split("Options:", 1)[1].splitlines():
        m = re.match(r"\s+(?:-\w,)?(--[\w-]+)\s*(\S*)\s*(.*)", line)
        if not m or m.group(1) == "--help":
            continue
        kind, desc = m.group(2), m.group(3)
        choices = None
        c = re.search(r"\{([^}]*)\}", kind)
        if c:
            choices = set(c.group(1).split(","))
        else:
            p = re.search(r"\(([\w-]+(?:, [\w-]+)+)", desc)
            if p:
                choices = set(p.group(1).split(", "))
        opts[m.group(1)] = choices
    return opts


def readme_options(line):
    """{--option: set of choices or None} named by a README usage line."""
    opts = {}
    for m in re.finditer(r"(--[\w-]+)(?:[ =]([\w-]+(?:\|[\w-]+)+))?", line):
        opts[m.group(1)] = set(m.group(2).split("|")) if m.group(2) else opts.get(m.group(1))
    opts.pop("--version", None)
    return opts


lines = usage_lines()
check(set(lines) >= {"robot", "base-twist", "simulate", "cost", "sensitivity", "plan", "search-bench"},
      f"the README shows every subcommand ({sorted(lines)})")
for sub, line in sorted(lines.items()):
    want, have = help_options(sub), readme_options(line)
    check(set(have) == set(want), f"{sub}: README options {sorted(have)} = --help's {sorted(want)}")
    for opt, choices in have.items():
        if choices is not None:
            check(want.get(opt) == choices, f"{sub} {opt}: README choices {sorted(choices)} = --help's {sorted(want.get(opt) or [])}")

# The defaults the CLI and Python share.
def help_default(sub, opt):
    h = subprocess.run([AEROM, sub, "--help"], capture_output=True, text=True).stdout
    m = re.search(re.escape(opt) + r" [^=\n]*?=(\S+)", h)
    return m.group(1) if m else None


def py_default(fn, arg):
    m = re.search(arg + r": \w+ = '?([^',)]+)'?", fn.__doc__)
    return m.group(1) if m else None


for sub, fn, pairs in (("simulate", aerom.simulate, [("--integrator", "integrator"), ("--steps", "steps"),
                                                        ("--rtol", "rtol"), ("--atol", "atol")]),
                       ("sensitivity", aerom.sensitivity, [("--wrt", "wrt"), ("--rtol", "rtol"), ("--atol", "atol")])):
    for opt, arg in pairs:
        cli, py = help_default(sub, opt), py_default(fn, arg)
        same = cli is not None and py is not None and (cli == py or (re.match(r"[\d.e+-]+$", cli) and float(cli) == float(py)))
        check(same, f"{sub} {opt} = {cli}, aerom.{fn.__name__}({arg}=...) = {py}")
check(help_options("plan")["--algorithm"] == set(aerom.search_algorithm_names()),
      "aerom plan --algorithm lists the registry's names, as the case file and Python")
# One table per name set: the CLI's choices, Python's tables and the case file's refusal agree.
check(help_options("simulate")["--integrator"] == set(aerom.integrator_names()),
      f"aerom simulate --integrator = aerom.integrator_names() ({aerom.integrator_names()})")
check(help_options("sensitivity")["--wrt"] == set(aerom.sensitivity_wrt_names()),
      f"aerom sensitivity --wrt = aerom.sensitivity_wrt_names() ({aerom.sensitivity_wrt_names()})")
examples = os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples")
minimal = ("robot: robots/zhao2022_aerom.urdf\nmode: free\nq0_deg: [5, -10, 10, 20, -10, -20]\n"
           "qf_deg: [-10, -20, 0, 0, 0, -40]\nT_s: 20\nlimits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}\n")
for field, edit, names in (("integrator.method", "integrator: {method: nope}\n", aerom.integrator_names()),
                           ("search.algorithm", "search: {algorithm: nope}\n", aerom.search_algorithm_names())):
    text = minimal + edit
    try:
        aerom.parse_case(text, "names.yaml", examples)
        check(False, f"{field}: 'nope' refused")
    except aerom.InputError as e:
        listed = str(e).split("is not one of ", 1)[-1]
        check(set(listed.split(", ")) == set(names), f"{field}: the case file lists the same names ({e})")
sys.exit(tally())

"""The Python tests' tally (python/test_*.py): check() records a failed check and goes on, so that
one run reports every failure; tally() prints "N passed, M failed" and gives the exit status.

Imported by the tests from their own folder, appended to sys.path after the build's package
(they run with -P, so that `import aerom` is the build's, never python/aerom's sources).
"""
failures = []
checks = 0


def check(cond, what):
    global checks
    checks += 1
    if not cond:
        failures.append(what)
        print("FAILED:", what)


def tally():
    print(f"{checks - len(failures)} passed, {len(failures)} failed")
    return 1 if failures else 0

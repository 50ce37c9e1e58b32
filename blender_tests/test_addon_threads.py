"""The add-on's automatic thread count follows OpenMP's wait policy as Blender started with it, and
leaves a window's interface a core."""

import os
import subprocess

import addon_support

PROBE = ("import sys; sys.path.insert(0, {addon!r}); from flowmotion_blender import package; "
         "print('AUTOMATIC', package.automatic_threads(False), package.automatic_threads(True))")


def automatic_threads_in_a_blender_started_with(policy):
    environment = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if policy is not None:
        environment["OMP_WAIT_POLICY"] = policy
    code = PROBE.format(addon=os.path.join(addon_support.REPOSITORY, "addon"))
    result = subprocess.run(["blender", "-b", "--factory-startup", "--python-exit-code", "1", "--python-expr", code],
                            env=environment, capture_output=True, text=True, timeout=120, check=True)
    line = next(line for line in result.stdout.splitlines() if line.startswith("AUTOMATIC"))
    return tuple(int(count) for count in line.split()[1:])


def test_every_core_only_when_openmp_waits_passively_and_one_left_to_a_window():
    # (headless, with a window): 0 is every core; a window's interface keeps one core to itself.
    cores = len(os.sched_getaffinity(0))
    assert automatic_threads_in_a_blender_started_with("PASSIVE") == (0, max(cores - 1, 1))
    assert automatic_threads_in_a_blender_started_with(None) == (1, 1)
    assert automatic_threads_in_a_blender_started_with("ACTIVE") == (1, 1)

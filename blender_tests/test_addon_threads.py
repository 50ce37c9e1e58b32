"""The add-on's automatic thread count follows OpenMP's wait policy as Blender started with it."""

import os
import subprocess

import addon_support

PROBE = ("import sys; sys.path.insert(0, {addon!r}); from flowmotion_blender import package; "
         "print('AUTOMATIC', package.automatic_threads())")


def automatic_threads_in_a_blender_started_with(policy):
    environment = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if policy is not None:
        environment["OMP_WAIT_POLICY"] = policy
    code = PROBE.format(addon=os.path.join(addon_support.REPOSITORY, "addon"))
    result = subprocess.run(["blender", "-b", "--factory-startup", "--python-exit-code", "1", "--python-expr", code],
                            env=environment, capture_output=True, text=True, timeout=120, check=True)
    line = next(line for line in result.stdout.splitlines() if line.startswith("AUTOMATIC"))
    return int(line.split()[1])


def test_every_core_only_when_openmp_waits_passively():
    assert automatic_threads_in_a_blender_started_with("PASSIVE") == 0
    assert automatic_threads_in_a_blender_started_with(None) == 1
    assert automatic_threads_in_a_blender_started_with("ACTIVE") == 1

#!/usr/bin/env python3
"""Tests named after their sources (issue 26, item 6), checked on the tree:
  - every tests/<stem>_test.cc names a real source or header <stem>.cc/.h
    of core/, plugins/ or tools/ (end-to-end suites live in tests/scenarios/);
  - every source .cc of core/src, core/sim, core/report and plugins/ has its
    tests/<stem>_test.cc, or an entry below: the test file that covers it and
    why it has none of its own (no logic of its own, or a private part of
    another header's implementation).
Exits 1 naming each file out of place and what to do.
  tests/structure/test_names.py SOURCE_DIR"""
import os
import sys

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..', '..')

# source stem -> (covering test file, why it has no test file of its own)
COVERED_ELSEWHERE = {
    'camera_format': ('tests/camera_file_test.cc', "a private part of camera_file.h's readers"),
    'camera_opencv': ('tests/camera_file_test.cc', "camera_file.h's OpenCV FileStorage reader"),
    'camera_ros': ('tests/camera_file_test.cc', "camera_file.h's ROS camera_info reader"),
    'camera_visp': ('tests/camera_file_test.cc', "camera_file.h's ViSP XML reader"),
    'manifest_reader': ('tests/dataset_test.cc',
                        'the private reader behind LoadDataset (and LoadBoardFile)'),
    'yaml_keys': ('tests/scenarios/parser_hardening_test.cc',
                  'the private checks of unknown and duplicate keys of every YAML reader'),
    'zhang_fit': ('tests/intrinsics_test.cc',
                  "the private Zhang fit behind intrinsics.h, against cv::calibrateCamera"),
    'raw_corners': ('tests/known_camera_test.cc',
                    'the private PnP and corner errors of known_camera.cc and view_pose.cc'),
    'version': ('tests/scenarios/cli_test.cc', 'a constant string: every tool prints it'),
    'builtin_plugins': ('tests/scenarios/registry_contract_test.cc',
                        'no logic: the symbol that keeps librwhe_plugins loaded'),
    'link_builtin_plugins': ('tests/scenarios/registry_contract_test.cc',
                             'no logic: it only refers to that symbol'),
    'visp_loader': ('tests/scenarios/registry_contract_test.cc',
                    "a thin loader of ViSP's vision library, on its first use"),
    'plan_predict': ('tests/plan_test.cc', "a private part of plan.h's planner (plan_internal.h)"),
    'plan_reach': ('tests/plan_test.cc', "a private part of plan.h's planner (plan_internal.h)"),
    'plan_search': ('tests/plan_test.cc', "a private part of plan.h's planner (plan_internal.h)"),
}


def stems_under(folders, exts):
    out = {}
    for folder in folders:
        for dirpath, _, files in os.walk(os.path.join(root, folder)):
            for f in files:
                stem, ext = os.path.splitext(f)
                if ext in exts:
                    out.setdefault(stem, os.path.relpath(os.path.join(dirpath, f), root))
    return out


problems = []
sources = stems_under(['core', 'plugins', 'tools'], {'.cc', '.h'})
tests_dir = os.path.join(root, 'tests')
tests = sorted(f[:-len('_test.cc')] for f in os.listdir(tests_dir) if f.endswith('_test.cc'))
for t in tests:
    if t not in sources:
        problems.append(f'tests/{t}_test.cc: no source {t}.cc or {t}.h in core/, plugins/ or '
                        f'tools/; name it after the source it tests, or move it to tests/scenarios/')

with_logic = stems_under(['core/src', 'core/sim', 'core/report', 'plugins'], {'.cc'})
for stem, path in sorted(with_logic.items()):
    if stem in tests:
        continue
    entry = COVERED_ELSEWHERE.get(stem)
    if entry is None:
        problems.append(f'{path}: no tests/{stem}_test.cc; write one, or name the test file that '
                        f'covers it (and why) in COVERED_ELSEWHERE of {os.path.relpath(__file__, root)}')
    elif not os.path.exists(os.path.join(root, entry[0])):
        problems.append(f'{path}: its covering test {entry[0]} does not exist')
for stem in sorted(set(COVERED_ELSEWHERE) - set(with_logic)):
    problems.append(f'COVERED_ELSEWHERE names {stem}, which is no source of core/ or plugins/')
for stem in sorted(set(COVERED_ELSEWHERE) & set(tests)):
    problems.append(f'COVERED_ELSEWHERE names {stem}, which has tests/{stem}_test.cc: drop the entry')

scenario_dir = os.path.join(tests_dir, 'scenarios')
scenarios = [f for f in os.listdir(scenario_dir) if f.endswith('_test.cc')] if os.path.isdir(scenario_dir) else []
print(f'test_names: {len([t for t in tests if t in sources])} of {len(tests)} test files named after a source, {len(scenarios)} scenario '
      f'suites; {len(with_logic)} sources, {len(set(with_logic) & set(tests))} with a test '
      f'file of their own, {len(COVERED_ELSEWHERE)} covered elsewhere')
for p in problems:
    print('test_names: ' + p)
sys.exit(1 if problems else 0)

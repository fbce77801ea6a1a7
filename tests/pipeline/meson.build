test_pipeline = executable('test_pipeline',
  files('main.cpp', 'test_animator.cpp', 'test_faults.cpp', 'test_cli_faults.cpp', 'test_plan.cpp', 'test_frame_output.cpp',
        'test_accounting.cpp', 'test_auto_run.cpp', 'test_range.cpp', 'test_range_cache.cpp', 'test_range_scan.cpp', 'test_timeline.cpp',
        'test_regroup_policy.cpp', 'test_on_demand.cpp'),
  cpp_args : boost_test_args,
  dependencies : [pipeline_dep, boost_test_dep, test_support_dep, av_deps])  # FFmpeg: support/movie_probe.hpp decodes the movies
test('pipeline', test_pipeline, suite : 'pipeline', timeout : 300, env : test_env)

# One Boost.Test executable per module, registered with test(); suites mirror src/.
boost_test_args = ['-DBOOST_TEST_DYN_LINK']
# Helpers shared by the suites (tests/support/), included as "support/...".
test_support_dep = declare_dependency(include_directories : include_directories('.'))
test_env = environment({'BOOST_TEST_LOG_LEVEL' : 'test_suite', 'TVVR_BUILD_DIR' : meson.project_build_root(),
                          'TVVR_SOURCE_DIR' : meson.project_source_root()})
foreach m : ['runtime', 'volume', 'io', 'render', 'composite', 'output', 'metrics', 'model', 'serve', 'pipeline', 'app', 'bench']
  subdir(m)
endforeach

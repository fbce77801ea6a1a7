test_serve = executable('test_serve',
  files('main.cpp', 'test_rules.cpp', 'test_server.cpp', 'test_refusals.cpp', 'test_cli.cpp', 'test_explore.cpp', 'test_explore_server.cpp'),
  cpp_args : boost_test_args,
  dependencies : [serve_dep, json_dep, boost_test_dep, test_support_dep])
# test_cli.cpp runs the real build/tvvr, so the suite depends on it.
test('serve', test_serve, suite : 'serve', timeout : 120, env : test_env, depends : [tvvr])
# Debian's Chromium, headless, against a real `tvvr render --serve` (exit 77, skipped, when no
# Chromium is installed). Not parallel: it watches a run paced by --io-bandwidth.
browser_check = executable('browser_check',
  files('browser_check.cpp'),
  dependencies : [runtime_dep, json_dep, test_support_dep])
test('browser', browser_check, suite : 'serve', timeout : 90, env : test_env, depends : [tvvr], is_parallel : false)
# The same browser against `tvvr view` and `tvvr explore`: another origin's page and another
# Host (the render's are browser_check's).
cross_origin_check = executable('cross_origin_check',
  files('cross_origin_check.cpp'),
  dependencies : [runtime_dep, json_dep, test_support_dep])
test('cross-origin-browser', cross_origin_check, suite : 'serve', timeout : 90, env : test_env, depends : [tvvr], is_parallel : false)
# The same browser driving `tvvr explore`: play, drag, wheel, a preset, keep a view.
explore_check = executable('explore_check',
  files('explore_check.cpp'),
  dependencies : [runtime_dep, output_dep, json_dep, test_support_dep])
test('explore-browser', explore_check, suite : 'serve', timeout : 90, env : test_env, depends : [tvvr], is_parallel : false)

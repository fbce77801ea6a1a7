# Tests of src/metrics/: none yet.

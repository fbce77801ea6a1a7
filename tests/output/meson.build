# Tests of src/output/: none yet.

# Tests of src/pipeline/: none yet.

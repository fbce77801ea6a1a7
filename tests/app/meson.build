# Tests of src/app/: none yet.

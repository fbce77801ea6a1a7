# Tests of src/io/: none yet.

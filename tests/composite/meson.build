# Tests of src/composite/: none yet.

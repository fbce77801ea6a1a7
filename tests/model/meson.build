# Tests of src/model/: none yet.

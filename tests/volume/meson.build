# Tests of src/volume/: none yet.

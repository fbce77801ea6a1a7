# Tests of src/render/: none yet.

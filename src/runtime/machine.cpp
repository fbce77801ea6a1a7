// The machine: not built yet.

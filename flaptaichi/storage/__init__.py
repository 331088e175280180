"""Result files: HDF5 writers and readers, checkpoints, provenance. The only layer that touches files."""

"""Random contact generator: the baseline every learned generator must beat."""

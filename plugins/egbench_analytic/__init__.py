"""Model-based IK: workspace lookup by distance signature, Kabsch alignment, least-squares refinement."""

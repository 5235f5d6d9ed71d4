"""Ground-truth contact sets for training and testing grasp synthesis (DESIGN §7).

For each (gripper, object, view) the view is rendered exactly as a trial observes it, candidate N-tuples on the
2048-point cloud are scored (GQS, ε-quality, reachability, hand clearance) and the positives are stored with labels
per PSSN stage. Simulators are imported lazily through the registry.
"""

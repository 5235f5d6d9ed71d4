"""Example egbench plugins: the ``antipodal_example`` contact generator and the ``cubes_example`` object set."""

"""matching: time correspondence between two performances of the same act (the paper's STEP 2).

Works on plain arrays of visible-joint trajectories (millimetres, NaN for missing samples) and
returns a :class:`~matching.correspondence.Correspondence`. Knows nothing about inverse
kinematics, actors or cameras.
"""

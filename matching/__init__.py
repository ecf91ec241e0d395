"""matching: time correspondence between two performances of the same act (the paper's STEP 2).

Works on plain arrays of visible-joint trajectories (millimetres, NaN for missing samples) and
returns a :class:`~matching.correspondence.Correspondence`. Knows nothing about inverse
kinematics, actors or cameras::

    from matching import match, MatchParams, Anchor
    corr = match(suit, kimono, joints=("head", "right_wrist"), fps=59.94)
    corr.suit_time(kimono_frame)        # fractional suit frame of a kimono frame
"""

from .anchors import Anchor
from .api import match
from .correspondence import Correspondence, Energy, FlagSummary, MatchRecord
from .errors import MatchingInputError
from .params import MatchParams

__all__ = ["match", "MatchParams", "Anchor", "Correspondence", "Energy", "FlagSummary", "MatchRecord", "MatchingInputError"]

"""Figures and animations: the paper's panels (:mod:`.plotting`) and the crane animated
(:mod:`.animation`)."""

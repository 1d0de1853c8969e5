"""Floor 7, the workflows: ``run`` (solve + evaluate + assess + report of one design) and
``study`` (evaluate every design + assess each + sensitivities), composed of the verbs below.
"""

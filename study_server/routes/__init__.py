"""Routes: the blueprints per audience (the participant's :mod:`.participant`, the
researcher's :mod:`.researcher` and its live report :mod:`.live_analysis`), what each request
reads (:mod:`.context`) and the web's safety (keys in, CSRF, headers, JSON errors:
:mod:`.security`). Each phase's own routes are in its package's ``routes``."""

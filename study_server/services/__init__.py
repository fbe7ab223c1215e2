"""Services: what the study does, apart from how it is reached. The participant's journey
(:mod:`.journey`, with :mod:`.joining` and the per-address limit :mod:`.limits`), the
refusal of a step (:mod:`.refusal`), the server's keys (:mod:`.keys`) and the researcher's
logins (:mod:`.researcher_sessions`). Each phase's own steps are in its package
(:mod:`study_server.phases`)."""

"""Storage: database engines and durable transactions (:mod:`.db`), the journey's own tables
(:mod:`.tables`), the whole versioned schema (:mod:`.schema`, with the migrations' change of
constraints on either database, :mod:`.constraints`), statements run on the
driver (:mod:`.driver_statements`) and the group commit of many requests' writes
(:mod:`.group_commit`). Each phase keeps its own tables in its package's ``storage``."""

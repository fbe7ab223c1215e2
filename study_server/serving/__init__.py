"""Serving: the study on a production server, never Flask's debug server. Defaults and the
choice of server (:mod:`.listen`), waitress (:mod:`.waitress_serve`), granian
(:mod:`.granian_serve`), the factory for servers with several worker processes
(:mod:`.wsgi`, ``study_server.serving.wsgi:app_from_environment()``), and what a server keeps
for its whole life (:mod:`.long_lived`)."""

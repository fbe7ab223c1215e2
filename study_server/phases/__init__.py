"""The phases of a study: what a participant does between the instructions and the end.

A study design lists its phases in order (``[study] phases = ["comparisons"]``, the paper's
design, is the default); the journey (:mod:`study_server.services.journey`) walks them, so
that resume on reload, leaving early, preview mode and the completion codes cover every phase
without the phase doing anything for them (the states: :mod:`study_server.journey_states`).

Each phase is a package of its own, ``study_server/phases/<name>/``:

- ``__init__.py``: ``PHASE = Phase(...)`` (:class:`study_server.journey_states.Phase`): its
  state, its page, its design sections and their settings; it imports nothing but the leaf
  and the phase's own rules, so checking a design loads no storage and no routes;
- ``storage.py``: its tables, on :data:`study_server.storage.tables.metadata` (created with
  the schema; a table only added needs no migration, a changed one does:
  :data:`study_server.storage.schema.MIGRATIONS`);
- ``steps.py``: ``enter`` and ``status`` (run by the journey) and the phase's own steps, run
  through :meth:`Journey.step <study_server.services.journey.Journey.step>` (writes: the
  session row locked, committed before the result is returned, possibly in another thread,
  so take what you need from the request first) or :meth:`Journey.read
  <study_server.services.journey.Journey.read>`. A step checks the participant is in its
  phase with ``journey.require_phase(session, name)``, marks activity with
  ``journey.touch``, and when it finishes the phase calls ``journey.advance`` inside the
  same transaction, which enters the next phase or completes the study;
- ``routes.py``: ``BLUEPRINTS``, its participant JSON and researcher pages (registered when a
  design lists the phase);
- ``templates/<name>/``: its pages (extending ``base.html``, including ``leave.html``);
  ``static/``: its scripts, served under ``/static/<name>/``.

How to add a phase: write that folder, and add one line to
:data:`study_server.journey_states.PHASES`, ``"<name>": "<state>"`` (the state at most 16
characters, not one of the journey's own). :mod:`study_server.phases.writing` is a full
example with its own design section, table, routes, pages and researcher export.
"""

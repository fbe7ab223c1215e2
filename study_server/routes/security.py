"""The web's safety: CSRF, security headers, the session cookie and JSON errors.

Every error a client can cause is a 4xx with a JSON body ``{"error": why}``. The keys
themselves (the secret key, the researcher's token) are :mod:`study_server.services.keys`'s.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable
from typing import Any

from flask import (
    Flask,
    Request,
    Response,
    abort,
    current_app,
    has_request_context,
    jsonify,
    request,
    session,
)
from flask.sessions import SecureCookieSession, SecureCookieSessionInterface
from itsdangerous import BadSignature
from werkzeug.exceptions import HTTPException

from study_server.services.keys import tokens_match

__all__ = [
    "CONTENT_SECURITY_POLICY",
    "CSRF_FIELD",
    "CSRF_HEADER",
    "SECURITY_HEADERS",
    "VERIFIED_COOKIES",
    "StudySessionInterface",
    "csrf_token",
    "install_security",
    "require_csrf",
]

CONTENT_SECURITY_POLICY = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "connect-src 'self'; form-action 'self'; base-uri 'none'; frame-ancestors 'none'"
)
"""No inline script, no inline style, nothing from elsewhere."""
CSRF_FIELD = "csrf_token"
"""Form field carrying the CSRF token."""
CSRF_HEADER = "X-CSRF-Token"
"""Header carrying the CSRF token on JSON requests."""
SECURITY_HEADERS = {
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    "Cross-Origin-Opener-Policy": "same-origin",
    "Permissions-Policy": "camera=(), microphone=(), geolocation=()",
}
"""Sent with every response (the server's own refusals too:
:mod:`study_server.serving.waitress_serve`)."""
VERIFIED_COOKIES = 4096
"""Most session cookies remembered as checked (all are forgotten when it is reached)."""
_PLAIN = (str, int, float, bool, type(None))
_CACHEABLE = ("/static/", "/assets/")
"""Paths of scripts and styles: revalidated (ETag), not ``no-store``."""
_SECURITY_PAIRS = tuple(SECURITY_HEADERS.items())
_NO_STORE = ("Cache-Control", "no-store")


class StudySessionInterface(SecureCookieSessionInterface):
    """The signed cookie session, marked ``Secure`` whenever the request came over HTTPS:
    directly, or through a reverse proxy whose ``X-Forwarded-Proto`` the server was told to
    trust (``quixote serve --trusted-proxy``). ``SESSION_COOKIE_SECURE`` forces the flag.

    A cookie whose signature was checked is remembered (at most :data:`VERIFIED_COOKIES`,
    with the time it was signed), so a participant's next requests, which send the same
    cookie, are not checked and decoded again: the cookie's text, under the same keys, is
    the same session until the lifetime from its signing runs out, exactly as the check
    would find. Only sessions of plain values (text, numbers, booleans) are remembered, and
    each request gets its own copy."""

    def __init__(self) -> None:
        self._verified: dict[tuple, tuple[dict, int]] = {}

    def open_session(self, app: Flask, request: Request) -> SecureCookieSession | None:
        value = request.cookies.get(self.get_cookie_name(app))
        if not value or not app.secret_key:
            return super().open_session(app, request)
        key = (value, app.secret_key, tuple(app.config["SECRET_KEY_FALLBACKS"] or ()))
        max_age = int(app.permanent_session_lifetime.total_seconds())
        known = self._verified.get(key)
        if known is not None and 0 <= int(time.time()) - known[1] <= max_age:
            return self.session_class(known[0])
        try:
            data, signed = self.get_signing_serializer(app).loads(
                value, max_age=max_age, return_timestamp=True)
        except BadSignature:
            return self.session_class()
        if isinstance(data, dict) and all(isinstance(v, _PLAIN) for v in data.values()):
            if len(self._verified) >= VERIFIED_COOKIES:
                self._verified.clear()
            self._verified[key] = (dict(data), int(signed.timestamp()))
        return self.session_class(data)

    def save_session(self, app: Flask, session: SecureCookieSession,
                     response: Response) -> None:
        if session and not self.should_set_cookie(app, session):
            # Nothing to send but what Flask's own would: the Vary header of a session read
            if session.accessed:
                response.vary.add("Cookie")
            return
        super().save_session(app, session, response)

    def get_cookie_secure(self, app: Flask) -> bool:
        return bool(app.config["SESSION_COOKIE_SECURE"]) or (
            has_request_context() and request.is_secure)


def csrf_token() -> str:
    """This browser session's CSRF token (created on first use)."""
    if CSRF_FIELD not in session:
        session[CSRF_FIELD] = secrets.token_urlsafe(24)
    return session[CSRF_FIELD]


def require_csrf() -> None:
    """Abort with 403 unless the request carries this session's CSRF token."""
    given = request.headers.get(CSRF_HEADER) or request.form.get(CSRF_FIELD)
    expected = session.get(CSRF_FIELD)
    if not expected or not tokens_match(given, expected):
        abort(403, description="missing or wrong CSRF token")


def _json_error(error: HTTPException) -> tuple[Response, int]:
    message = error.description or error.name
    if error.code == 413:
        message = (f"request body too large; expected at most "
                   f"{current_app.config['MAX_CONTENT_LENGTH']} bytes")
    response = jsonify(error=message, status=error.code)
    return response, error.code or 500


def _with_security_headers(wsgi_app: Callable) -> Callable:
    """``wsgi_app`` sending :data:`SECURITY_HEADERS` (those the response does not set itself)
    and ``Cache-Control: no-store`` (but for scripts and styles) with every response.

    Added to the WSGI headers as they are sent, in one pass over a list of a few pairs: as a
    Flask ``after_request`` function, the same through werkzeug's ``Headers`` (each name
    looked up case-insensitively, each value checked) cost a tenth of an answer's CPU."""
    def application(environ: dict, start_response: Callable) -> Any:
        cacheable = environ.get("PATH_INFO", "").startswith(_CACHEABLE)

        def start(status: str, headers: list[tuple[str, str]], exc_info=None):
            present = {name.lower() for name, _ in headers}
            if not cacheable and "cache-control" in present:
                headers[:] = [pair for pair in headers if pair[0].lower() != "cache-control"]
            headers.extend(pair for pair in _SECURITY_PAIRS if pair[0].lower() not in present)
            if not cacheable:
                headers.append(_NO_STORE)
            return start_response(status, headers, exc_info)

        return wsgi_app(environ, start)

    return application


def install_security(app: Flask) -> None:
    """Security headers on every response, JSON bodies on every HTTP error, the session
    cookie ``Secure`` over HTTPS."""
    app.session_interface = StudySessionInterface()
    app.wsgi_app = _with_security_headers(app.wsgi_app)
    app.register_error_handler(HTTPException, _json_error)

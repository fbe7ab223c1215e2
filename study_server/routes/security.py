"""The web's safety: CSRF, security headers, the session cookie and JSON errors.

Every error a client can cause is a 4xx with a JSON body ``{"error": why}``. The keys
themselves (the secret key, the researcher's token) are :mod:`study_server.services.keys`'s.
"""

from __future__ import annotations

import secrets

from flask import (
    Flask,
    Response,
    abort,
    current_app,
    has_request_context,
    jsonify,
    request,
    session,
)
from flask.sessions import SecureCookieSessionInterface
from werkzeug.exceptions import HTTPException

from study_server.services.keys import tokens_match

__all__ = [
    "CONTENT_SECURITY_POLICY",
    "CSRF_FIELD",
    "CSRF_HEADER",
    "SECURITY_HEADERS",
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
_CACHEABLE = ("/static/", "/assets/")
"""Paths of scripts and styles: revalidated (ETag), not ``no-store``."""


class StudySessionInterface(SecureCookieSessionInterface):
    """The signed cookie session, marked ``Secure`` whenever the request came over HTTPS:
    directly, or through a reverse proxy whose ``X-Forwarded-Proto`` the server was told to
    trust (``quixote serve --trusted-proxy``). ``SESSION_COOKIE_SECURE`` forces the flag."""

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


def _headers(response: Response) -> Response:
    # One pass over the response's headers (a setdefault per header scans them all, on
    # every request).
    present = {name.lower() for name in response.headers.keys()}  # noqa: SIM118 (Headers)
    response.headers.extend([(name, value) for name, value in SECURITY_HEADERS.items()
                             if name.lower() not in present])
    if not request.path.startswith(_CACHEABLE):
        response.headers["Cache-Control"] = "no-store"
    return response


def install_security(app: Flask) -> None:
    """Security headers on every response, JSON bodies on every HTTP error, the session
    cookie ``Secure`` over HTTPS."""
    app.session_interface = StudySessionInterface()
    app.after_request(_headers)
    app.register_error_handler(HTTPException, _json_error)

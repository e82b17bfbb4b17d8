"""
The operator console's web server: one page, its state over server-sent events, answers in.

ROS-free (standard library only), so it is tested without a ROS graph; ``nodes/console_node``
fills a ``ConsoleState`` from the learner's topics and publishes what ``check_answer`` lets
through. Requests are refused (403) when they come from another origin (``Origin`` or
``Sec-Fetch-Site``), name another host (DNS rebinding), or lack the token when one is set.

Bounded against hostile clients: at most ``MAX_CONNECTIONS`` connections are served at once
(one thread each; beyond, a 503 at once, no thread), every socket read and write times out
after ``READ_TIMEOUT`` seconds (a partial body or an idle connection is dropped), a bad
``Content-Length`` or body is a 400, and the state is encoded once per version, whatever the
number of clients. An error in a handler is one line on stderr, never a traceback.
"""

from __future__ import annotations

import hmac
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
import json
import pathlib
import sys
import threading
from typing import Any, Callable, Optional
from urllib.parse import parse_qs, urlsplit

WEB_DIR = pathlib.Path(__file__).resolve().parent / 'web'
FILES = {'/': ('index.html', 'text/html; charset=utf-8'),
         '/index.html': ('index.html', 'text/html; charset=utf-8'),
         '/console.js': ('console.js', 'text/javascript; charset=utf-8'),
         '/console.css': ('console.css', 'text/css; charset=utf-8')}
PUBLIC = ('/console.js', '/console.css')      # static code and style: no token needed
LOCAL_HOSTS = ('127.0.0.1', 'localhost', '::1')
WORDS = {'a': 'A', 'b': 'B', 'same': 'same', 'undo': 'undo'}
MAX_BODY = 1024
MAX_CONNECTIONS = 256          # served at once (the SSE streams among them)
READ_TIMEOUT = 10.0            # seconds a socket read or write may wait
BAD_TOKEN = 'missing or wrong token'
CSP = ("default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
       "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'")


class AnswerRefused(ValueError):
    """An answer the console will not send (or the learner did not take), with its status."""

    def __init__(self, reason: str, status: int = 409) -> None:
        super().__init__(reason)
        self.status = status


class ConsoleState:
    """The page's whole view as one JSON-able dict, versioned; waiters wake on each change."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._doc: dict[str, Any] = {}
        self._version = 0
        self._encoded: tuple[int, bytes] = (-1, b'')
        self.closed = False

    def update(self, **fields: Any) -> int:
        """Merge ``fields`` into the view and wake every waiter; return the new version."""
        with self._cond:
            self._doc = {**self._doc, **fields}
            self._version += 1
            self._cond.notify_all()
            return self._version

    def snapshot(self) -> tuple[int, dict[str, Any]]:
        with self._cond:
            return self._version, dict(self._doc)

    def encoded(self) -> tuple[int, bytes]:
        """Return the version and its JSON (``{"version": v, ...}``), encoded once per version."""
        with self._cond:
            if self._encoded[0] != self._version:
                doc = {'version': self._version, **self._doc}
                self._encoded = (self._version, json.dumps(doc, default=str).encode())
            return self._encoded

    def wait(self, seen: int, timeout: float) -> tuple[int, dict[str, Any]]:
        """Return as soon as the version differs from ``seen`` (or after ``timeout``)."""
        with self._cond:
            self._cond.wait_for(lambda: self._version != seen or self.closed, timeout)
            return self._version, dict(self._doc)

    def close(self) -> None:
        with self._cond:
            self.closed = True
            self._cond.notify_all()


def check_answer(doc: dict[str, Any], query_id: Any, word: Any) -> str:
    """
    Return the id-qualified answer text to publish (``'3 A'``, ``'3 same'``, ``'2 undo'``).

    ``A``/``B``/``same`` must name the open query; ``undo`` must name the last answered one
    (``doc['undo_id']``). Raises ``AnswerRefused`` otherwise; nothing is sent then.
    """
    if not isinstance(word, str) or word.strip().lower() not in WORDS:
        raise AnswerRefused(f'answer must be one of A, B, same, undo; got {word!r}')
    if isinstance(query_id, bool) or not isinstance(query_id, int):
        raise AnswerRefused(f'query_id must be an integer, got {query_id!r}')
    word = WORDS[word.strip().lower()]
    if word == 'undo':
        target = doc.get('undo_id')
        if target is None:
            raise AnswerRefused('nothing to undo')
        if query_id != target:
            raise AnswerRefused(f'undo names query {query_id}, the last answered is {target}')
        return f'{query_id} undo'
    query = doc.get('query')
    if not query:
        raise AnswerRefused('no query is open')
    if query_id != query['id']:
        raise AnswerRefused(f'query {query_id} is not the open query ({query["id"]})')
    if word == 'same' and not query.get('equal_answers'):
        raise AnswerRefused('this learner does not take "about the same" answers')
    return f'{query_id} {word}'


class ConsoleServer:
    """``ThreadingHTTPServer`` in a daemon thread serving the page, ``/state``, ``/events``."""

    def __init__(self, state: ConsoleState, submit: Callable[[str], Optional[str]],
                 host: str = '127.0.0.1', port: int = 8080, token: str = '',
                 keepalive: float = 10.0, read_timeout: float = READ_TIMEOUT,
                 max_connections: int = MAX_CONNECTIONS) -> None:
        if host not in LOCAL_HOSTS and not token:
            raise ValueError(f'serving on {host!r} (beyond localhost) needs a token')
        self.state, self.submit, self.token = state, submit, token
        self.keepalive, self.read_timeout = keepalive, read_timeout
        try:
            self.httpd = BoundedHTTPServer((host, port), _handler(self), max_connections)
        except OSError as exc:
            raise ValueError(f'cannot serve on {host}:{port}: {exc.strerror}; set the port '
                             'parameter (0 picks a free one)') from None
        self.host, self.port = host, self.httpd.server_address[1]
        self._thread: Optional[threading.Thread] = None
        self.refused = 0

    @property
    def url(self) -> str:
        shown = 'localhost' if self.host in LOCAL_HOSTS else self.host
        return f'http://{shown}:{self.port}/' + (f'?token={self.token}' if self.token else '')

    def allowed_hosts(self) -> set[str]:
        names = LOCAL_HOSTS if self.host in LOCAL_HOSTS else (self.host,)
        return {f'{n}:{self.port}' if ':' not in n else f'[{n}]:{self.port}' for n in names}

    def start(self) -> 'ConsoleServer':
        self._thread = threading.Thread(target=self.httpd.serve_forever, daemon=True,
                                        name='console-http')
        self._thread.start()
        return self

    def stop(self) -> None:
        self.state.close()
        self.httpd.shutdown()
        self.httpd.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5)


class BoundedHTTPServer(ThreadingHTTPServer):
    """A thread per connection, at most ``max_connections`` at once; errors in one line."""

    daemon_threads = True
    request_queue_size = 128          # the listen backlog (5 by default): accept, then refuse

    def __init__(self, address: tuple[str, int], handler: type, max_connections: int) -> None:
        super().__init__(address, handler)
        self.max_connections = max_connections
        self._slots = threading.BoundedSemaphore(max_connections)
        self.busy = 0                 # connections refused (503) because all slots were taken
        self.errors = 0               # handler errors (each one line on stderr)

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(blocking=False):
            self.busy += 1
            try:
                request.settimeout(1.0)
                body = b'{"error": "the console is serving too many connections"}'
                request.sendall(b'HTTP/1.1 503 Service Unavailable\r\nConnection: close\r\n'
                                b'Content-Type: application/json\r\nContent-Length: '
                                + str(len(body)).encode() + b'\r\n\r\n' + body)
            except OSError:
                pass
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except Exception:  # noqa: B902 - no thread started: give the slot back, then raise
            self._slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def handle_error(self, request: Any, client_address: Any) -> None:
        """Say a handler's error in one line (a client that went away is no traceback)."""
        self.errors += 1
        exc = sys.exc_info()[1]
        if isinstance(exc, OSError):          # reset, broken pipe, timeout: the client left
            return
        print(f'console: error serving {client_address[0]}: {type(exc).__name__}: '
              f"{' '.join(str(exc).split())[:200]}", file=sys.stderr, flush=True)


def _handler(server: ConsoleServer) -> type:
    class Handler(ConsoleHandler):
        console = server
        timeout = server.read_timeout
    return Handler


class ConsoleHandler(BaseHTTPRequestHandler):
    """One request: the checks first, then a file, the state, the event stream or an answer."""

    console: ConsoleServer
    protocol_version = 'HTTP/1.1'
    server_version = 'pref-learning-console'
    head_only = False

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base's name
        """Keep the operator's terminal quiet: the node logs what matters."""

    # -- checks -------------------------------------------------------------------------------
    def _refusal(self) -> Optional[tuple[int, str]]:
        """Return ``(status, reason)`` when the request must be refused, else None."""
        c = self.console
        host = self.headers.get('Host', '')
        if not c.token and host not in c.allowed_hosts():
            return 403, f'host {host!r} is not this console'
        origin = self.headers.get('Origin')
        if origin is not None and origin != f'http://{host}':
            return 403, f'origin {origin!r} is not this console'
        if self.headers.get('Sec-Fetch-Site', 'same-origin') not in ('same-origin', 'none'):
            return 403, 'cross-site request'
        if c.token and urlsplit(self.path).path not in PUBLIC:
            given = self.headers.get('X-Console-Token') or parse_qs(
                urlsplit(self.path).query).get('token', [''])[0]
            if not hmac.compare_digest(given.encode(), c.token.encode()):
                return 403, BAD_TOKEN
        return None

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header('Content-Type', ctype)
        self.send_header('Content-Length', str(len(body)))
        self.send_header('Cache-Control', 'no-store')
        self.send_header('Content-Security-Policy', CSP)
        self.send_header('X-Content-Type-Options', 'nosniff')
        self.send_header('Referrer-Policy', 'no-referrer')
        self.end_headers()
        if not self.head_only:
            self.wfile.write(body)

    def _json(self, status: int, doc: Any) -> None:
        self._send(status, json.dumps(doc).encode(), 'application/json')

    def _refuse(self, status: int, reason: str) -> None:
        self.console.refused += 1
        if reason == BAD_TOKEN and urlsplit(self.path).path in ('/', '/index.html'):
            return self._send(status, (WEB_DIR / 'token.html').read_bytes(),
                              'text/html; charset=utf-8')
        self._json(status, {'error': reason})

    # -- methods ------------------------------------------------------------------------------
    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        """Serve the page and its assets, ``/state`` or the ``/events`` stream."""
        bad = self._refusal()
        if bad is not None:
            return self._refuse(*bad)
        route = urlsplit(self.path).path
        if route in FILES:
            name, ctype = FILES[route]
            return self._send(200, (WEB_DIR / name).read_bytes(), ctype)
        if route == '/state':
            return self._send(200, self.console.state.encoded()[1], 'application/json')
        if route == '/events':
            return self._events()
        return self._refuse(404, f'no such page {route!r}')

    def do_HEAD(self) -> None:  # noqa: N802 - http.server's name
        """Answer as GET would, headers only."""
        self.head_only = True
        self.do_GET()

    def do_POST(self) -> None:  # noqa: N802 - http.server's name
        """Take ``{"query_id": k, "answer": "A"}`` on ``/answer``, checked, then sent."""
        bad = self._refusal()
        if bad is None and self.headers.get('Origin') is None:
            bad = (403, 'an answer must carry its Origin')
        if bad is None and urlsplit(self.path).path != '/answer':
            bad = (404, 'answers go to /answer')
        if bad is None and not self.headers.get('Content-Type', '').startswith(
                'application/json'):
            bad = (415, 'an answer is JSON')
        given = (self.headers.get('Content-Length') or '0').strip()
        length = int(given) if given.isascii() and given.isdigit() and len(given) < 10 else -1
        if bad is None and length < 0:
            bad = (400, f'Content-Length must be a number of bytes, got {given[:20]!r}')
        if bad is None and not 0 < length <= MAX_BODY:
            bad = (413, f'an answer is 1 to {MAX_BODY} bytes')
        if bad is not None:
            self.close_connection = True
            return self._refuse(*bad)
        try:
            body = json.loads(self.rfile.read(length))
        except (ValueError, RecursionError) as exc:   # not JSON, not UTF-8, or nested deeply
            self.close_connection = True
            return self._refuse(400, f'an answer is a JSON object ({type(exc).__name__})')
        try:
            if not isinstance(body, dict):
                raise AnswerRefused('an answer is a JSON object')
            text = check_answer(self.console.state.snapshot()[1], body.get('query_id'),
                                body.get('answer'))
            taken = self.console.submit(text)
        except AnswerRefused as exc:
            return self._refuse(exc.status, str(exc))
        except ValueError as exc:
            return self._refuse(409, str(exc))
        return self._json(200, {'sent': text, 'taken': taken or f'sent {text!r}'})

    def _events(self) -> None:
        self.send_response(200)
        self.send_header('Content-Type', 'text/event-stream')
        self.send_header('Cache-Control', 'no-store')
        self.send_header('Connection', 'close')
        self.end_headers()
        self.close_connection = True
        if self.head_only:
            return
        state, seen = self.console.state, -1
        try:
            while not state.closed:
                state.wait(seen, self.console.keepalive)
                version, data = state.encoded()
                if version == seen:
                    self.wfile.write(b': keepalive\n\n')
                else:
                    self.wfile.write(b'id: %d\nevent: state\ndata: %s\n\n' % (version, data))
                    seen = version
                self.wfile.flush()
        except OSError:                # the client went away (reset, broken pipe, timeout)
            pass

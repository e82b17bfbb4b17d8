"""The console's HTTP server under hostile clients: bad bodies, slow, many, gone; HEAD; size."""

import http.client
import json
import socket
import struct
import threading
import time

import numpy as np
from pref_learning_ros.display.console_server import ConsoleServer, ConsoleState
from pref_learning_ros.display.console_view import ConsoleView
from pref_learning_ros.display.scene import coarsen
from pref_learning_ros.environments import load_scenario
import pytest


@pytest.fixture
def server():
    st = ConsoleState()
    st.update(query={'id': 2, 'equal_answers': False}, undo_id=1)
    sent = []
    srv = ConsoleServer(st, sent.append, '127.0.0.1', 0, keepalive=0.1, read_timeout=0.5,
                        max_connections=16).start()
    yield srv, sent
    srv.stop()


def _raw(srv, data, wait=3.0):
    """Send raw bytes; return everything the server sends before it closes (or ``wait``)."""
    s = socket.create_connection(('127.0.0.1', srv.port), timeout=wait)
    s.sendall(data)
    out = b''
    try:
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            out += chunk
    except socket.timeout:
        out += b'<still open>'
    s.close()
    return out


def _post(srv, body, length=None):
    own = f'http://127.0.0.1:{srv.port}'
    head = (f'POST /answer HTTP/1.1\r\nHost: 127.0.0.1:{srv.port}\r\nOrigin: {own}\r\n'
            f'Content-Type: application/json\r\n'
            f'Content-Length: {len(body) if length is None else length}\r\n\r\n')
    return _raw(srv, head.encode() + body)


@pytest.mark.parametrize('body, length, status', [
    (b'{"query_id": 2, "answer": "A"}', 'abc', b'400'),
    (b'{"query_id": 2, "answer": "A"}', '-5', b'400'),
    (b'{"query_id": 2, "answer": "A"}', '9' * 5000, b'400'),
    (b'[' * 1000, None, b'400'),
    (b'\xff\xfe{}', None, b'400'),
    (b'{"query_id": 2, "answer": "A"}', '4096', b'413'),
])
def test_a_bad_length_or_body_gets_a_400_and_nothing_is_sent(server, capsys, body, length,
                                                             status):
    srv, sent = server
    reply = _post(srv, body, length)
    assert reply.startswith(b'HTTP/1.1 ' + status), reply[:80]     # no response before
    assert b'"error"' in reply and sent == []
    assert 'Traceback' not in capsys.readouterr().err


def test_a_partial_body_does_not_hold_a_handler(server):
    srv, sent = server
    t0 = time.monotonic()
    reply = _post(srv, b'{"query_id": 2', length=100)     # 14 of 100 bytes, then silence
    assert b'<still open>' not in reply and time.monotonic() - t0 < 2.5
    assert sent == []


def test_connections_are_bounded_and_idle_ones_dropped(server):
    srv, _ = server
    before = threading.active_count()
    idle = [socket.create_connection(('127.0.0.1', srv.port), timeout=3) for _ in range(100)]
    time.sleep(0.2)
    assert threading.active_count() - before <= 16           # one thread each before: 100
    refused = 0
    for s in idle[16:]:
        refused += s.recv(100).startswith(b'HTTP/1.1 503')
    assert refused >= 100 - 16 - 2 and srv.httpd.busy >= refused
    for s in idle[:16]:                                       # dropped after the read timeout
        assert s.recv(100) == b''
    for s in idle:
        s.close()
    conn = http.client.HTTPConnection('127.0.0.1', srv.port, timeout=5)
    conn.request('GET', '/state')
    assert conn.getresponse().status == 200
    conn.close()


def _reset(s):
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack('ii', 1, 0))
    s.close()                                                # a reset, as a closed tab


def test_a_client_that_leaves_prints_no_traceback(server, capsys):
    srv, _ = server
    for route in ('/events', '/state', '/events', '/state'):
        s = socket.create_connection(('127.0.0.1', srv.port), timeout=3)
        s.sendall(f'GET {route} HTTP/1.1\r\nHost: 127.0.0.1:{srv.port}\r\n\r\n'.encode())
        if route == '/events':
            got = b''
            while b'event: state' not in got:
                got += s.recv(65536)
        _reset(s)
        for k in range(5):
            srv.state.update(n=k, big='x' * 200_000)
            time.sleep(0.05)
    time.sleep(0.3)
    assert 'Traceback' not in capsys.readouterr().err      # ConnectionResetError's before


def test_head_is_answered_like_get_without_a_body(server):
    srv, _ = server
    for path, ctype in (('/', 'text/html'), ('/state', 'application/json'),
                        ('/events', 'text/event-stream')):
        conn = http.client.HTTPConnection('127.0.0.1', srv.port, timeout=5)
        conn.request('HEAD', path)
        r = conn.getresponse()
        assert (r.status, r.read()) == (200, b''), path          # 501 before
        assert r.getheader('Content-Type').startswith(ctype)
        conn.close()


def test_a_huge_map_is_drawn_coarse_and_the_state_encoded_once():
    occ = np.random.default_rng(0).random((2000, 2000)) < 0.3
    drawn, cell = coarsen(occ, 0.05)
    assert drawn.shape == (250, 250) and cell == pytest.approx(0.4)
    assert drawn[0, 0] == occ[:8, :8].any()
    st = ConsoleState()
    view = ConsoleView(st, load_scenario('mobile-s'))
    view.on_grid(occ.astype(np.int8) * 100, 0.05, (0.0, 0.0))
    version, body = st.encoded()
    assert len(body) < 4_000_000                              # 63 MB before
    assert st.encoded()[1] is body                            # not re-encoded per client
    assert json.loads(body)['scene']['bounds'] == [0.0, 0.0, 100.0, 100.0]

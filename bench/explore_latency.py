#!/usr/bin/env python3
"""tvvr explore's targets, measured from outside: a synthetic series (16 steps of 128^3 f32 by
default), `tvvr explore SERIES -P 2 --image 512x512`, and
  A. GET /api/view latency with curl, one request at a time, over 20 views that change the camera
     and the step (each step not in memory then: read, cut, ray cast, composite, PNG, transport),
     and over 20 that change only the camera (the group keeps its bricks);
  B. a drag over the WebSocket: a view change every 16 ms for --drag-seconds, frames read as they
     come: frames delivered per second, and how far behind the newest view each frame is (in
     views sent since its own, in ms, and in frames: its age over the mean frame interval);
  C. a step not in memory: its view's latency against the time to read the step's file.
The per-frame stage times come from `tvvr render --no-output --metrics` of the same views.
Prints CSV-ish lines and the medians; run inside the exclusive CPU lock:

    flock -x /tmp/tvvr-cpu.lock bench/explore_latency.py BUILD_DIR [--steps 16] [--size 128]
        [--image 512] [-P 2] [--drag-seconds 5] [--no-ack]
The drag client acknowledges each frame it reads ({"type":"got","ticket":N}), as the page does
after drawing one; --no-ack for a server that predates acknowledgements.
"""
import argparse, base64, collections, csv, json, os, re, shutil, socket, statistics, subprocess, sys, tempfile, threading, time


def start_explore(tvvr, series, args, log):
    p = subprocess.Popen([tvvr, 'explore', series, '-P', str(args.P), '--image',
                          '%dx%d' % (args.image, args.image), '--serve', '127.0.0.1:0'],
                         stderr=open(log, 'w'), stdout=subprocess.DEVNULL)
    for _ in range(600):
        text = open(log).read()
        m = re.search(r'live view at http://127\.0\.0\.1:(\d+)/', text)
        if m:
            return p, int(m.group(1))
        if p.poll() is not None:
            sys.exit('tvvr explore ended: ' + text)
        time.sleep(0.05)
    sys.exit('no URL line')


STAGES = ('wait', 'read', 'render', 'handoff', 'encode')
server_timings = []  # the Server-Timing of every GET /api/view answered, in ms by stage, with the total


def curl_view(port, query):
    out = subprocess.run(['curl', '-s', '-o', os.devnull, '-D', '-', '-w', '\n%{http_code} %{time_total}',
                          'http://127.0.0.1:%d/api/view?%s' % (port, query)], capture_output=True, text=True).stdout
    head, last = out.rsplit('\n', 1)
    code, t = last.split()
    if code != '200':
        sys.exit('GET /api/view?%s: %s' % (query, code))
    m = re.search(r'^Server-Timing: (.*)$', head, re.M | re.I)
    if m:
        st = {k: float(v) for k, v in re.findall(r'(\w+);dur=([\d.]+)', m.group(1))}
        st['total'] = 1e3 * float(t)
        server_timings.append(st)
    return float(t)


def stage_line(rows):
    """Medians of each stage (ms) and of what is left of the client's time: transport."""
    if not rows:
        return 'no timings'
    med = {k: statistics.median(r.get(k, 0) for r in rows) for k in STAGES}
    left = statistics.median(r['total'] - sum(r.get(k, 0) for k in STAGES) for r in rows)
    return ', '.join('%s %.1f' % (k, med[k]) for k in STAGES) + ', transport and client %.1f (ms, medians)' % left


class ws:
    """A minimal WebSocket client: masked text frames out (zero key), whole messages in."""

    def __init__(self, port):
        self.s = socket.create_connection(('127.0.0.1', port))
        # No Nagle, as a browser's WebSocket (Chromium sets TCP_NODELAY on its sockets): else a
        # small message (a view change, an acknowledgement) sent while the last is not yet ACKed
        # by the server's TCP waits for that ACK, which may be delayed 40 ms.
        self.s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall(('GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n'
                        'Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n' % (port, key)).encode())
        self.buf = b''
        while b'\r\n\r\n' not in self.buf:
            self.buf += self.s.recv(4096)
        head, self.buf = self.buf.split(b'\r\n\r\n', 1)
        if not head.startswith(b'HTTP/1.1 101'):
            sys.exit('no WebSocket: ' + head.decode())
        self.lock = threading.Lock()

    def send(self, text):
        p = text.encode()
        n = len(p)
        h = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + n.to_bytes(2, 'big'))
        with self.lock:
            self.s.sendall(h + b'\0\0\0\0' + p)

    def next(self):
        while True:
            while len(self.buf) < 2:
                b = self.s.recv(1 << 16)
                if not b:
                    return None, None
                self.buf += b
            op, n, at = self.buf[0] & 0x0f, self.buf[1] & 0x7f, 2
            if n == 126:
                need = 4
            elif n == 127:
                need = 10
            else:
                need = 2
            while len(self.buf) < need:
                self.buf += self.s.recv(1 << 16)
            if n == 126:
                n, at = int.from_bytes(self.buf[2:4], 'big'), 4
            elif n == 127:
                n, at = int.from_bytes(self.buf[2:10], 'big'), 10
            while len(self.buf) < at + n:
                b = self.s.recv(1 << 20)
                if not b:
                    return None, None
                self.buf += b
            payload, self.buf = self.buf[at:at + n], self.buf[at + n:]
            if op == 9:  # ping
                with self.lock:
                    self.s.sendall(bytes([0x8a, 0x80 | len(payload)]) + b'\0\0\0\0' + payload)
                continue
            return op, payload


def drag(port, args, every_ms):
    """A view change every `every_ms` over one WebSocket; frames read as they come. "Behind" of a
    frame: the view changes the client sent after the frame's own view and before the frame
    arrived (the newer mouse positions the user has made by the time it shows)."""
    c = ws(port)
    if not args.no_ack:  # acknowledges from the start, as the page does on opening (ticket 0: no frame)
        c.send(json.dumps({'type': 'got', 'ticket': 0}))
    sent = []  # (time, azimuth)
    frames = []  # (time, azimuth of the view shown, its timing)
    done = threading.Event()

    def reader():
        head = None
        while not done.is_set():
            try:
                op, payload = c.next()
            except OSError:
                return
            if op is None:
                return
            if op == 1:
                m = json.loads(payload)
                if m.get('type') == 'view':
                    head = m
            elif op == 2 and head:
                frames.append((time.perf_counter(), head['view']['azimuth'], head.get('timing', {})))
                if not args.no_ack:  # drawn: the server may push the next (the page does this after drawing)
                    c.send(json.dumps({'type': 'got', 'ticket': head['ticket']}))
                head = None

    th = threading.Thread(target=reader, daemon=True)
    th.start()
    t0 = time.perf_counter()
    i = 0
    while time.perf_counter() - t0 < args.drag_seconds:
        az = 100 + i
        sent.append((time.perf_counter(), az))
        c.send(json.dumps({'type': 'view', 'azimuth': az, 'step': 5}))
        i += 1
        time.sleep(max(0, t0 + i * every_ms / 1000 - time.perf_counter()))
    time.sleep(1.0)
    done.set()
    if not frames:
        sys.exit('no frame came back during the drag')
    during = [f for f in frames if f[0] <= t0 + args.drag_seconds]
    fps = len(during) / args.drag_seconds
    sent_at = {az: t for t, az in sent}
    rows = []  # per frame: age, behind, timing
    for t, az, timing in frames:
        if az not in sent_at:
            continue
        r = dict(timing)
        r['total'] = 1e3 * (t - sent_at[az])
        r['behind'] = sum(1 for ts, a in sent if a > az and ts <= t)
        rows.append(r)
    # Frames behind, by view: for every view sent, the frames that arrived after it was sent and
    # still showed an older view, until the first frame of it or of a newer one (azimuths grow
    # with the views). That is how many stale frames the user sees after a move before the move
    # shows: with latest-wins, at most the one being rendered and the one being encoded or sent.
    stale = []
    k = 0
    for ts, a in sent:
        while k < len(frames) and frames[k][0] <= ts:
            k += 1
        n = 0
        for t, az, _ in frames[k:]:
            if az >= a:
                break
            n += 1
        else:
            continue  # no frame of it or of a newer view came: not counted
        stale.append(n)
    ages = [r['total'] for r in rows]
    behind = [r['behind'] for r in rows]
    interval = 1e3 * args.drag_seconds / max(1, len(during))
    print('B. drag, a change every %d ms: %d view changes in %.1f s, %d frames delivered: %.1f frames/s; a frame shows a view %.0f ms old '
          '(median, max %.0f): %.2f frame intervals (max %.2f); views sent since its own: median %d, max %d; histogram %s' %
          (every_ms, len(sent), args.drag_seconds, len(during), fps, q(ages), max(ages), q(ages) / interval, max(ages) / interval,
           q(behind), max(behind), dict(sorted(collections.Counter(behind).items()))))
    print('B.   frames behind (stale frames after a view was sent, before one of it or newer): median %d, max %d; histogram %s' %
          (q(stale), max(stale), dict(sorted(collections.Counter(stale).items()))))
    print('B.   where a frame\'s time went: ' + stage_line(rows))
    for r in sorted(rows, key=lambda r: -r['total'])[:3]:
        print('B.   oldest: %.1f ms, %d behind: ' % (r['total'], r['behind']) + ', '.join('%s %.1f' % (k, r.get(k, 0)) for k in STAGES))
    last_sent = sent[-1][1]
    c.s.close()
    print('B. the last frame shows azimuth %s, the last view sent %s' % (frames[-1][1] if frames else None, last_sent))
    return fps, max(stale)


def q(d):
    return sorted(d)[len(d) // 2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('build')
    ap.add_argument('--steps', type=int, default=16)
    ap.add_argument('--size', type=int, default=128)
    ap.add_argument('--image', type=int, default=512)
    ap.add_argument('-P', type=int, default=2)
    ap.add_argument('--drag-seconds', type=float, default=5)
    ap.add_argument('--no-ack', action='store_true',
                    help='the drag client acknowledges no frame (as before acknowledgements; a server without them needs this)')
    ap.add_argument('--no-render', action='store_true', help='skip the tvvr render of the same frames (its stage times)')
    args = ap.parse_args()
    tvvr = os.path.join(args.build, 'tvvr')
    tmp = tempfile.mkdtemp(prefix='tvvr-explore-bench-')
    series = os.path.join(tmp, 'series')
    subprocess.run([tvvr, 'synth', '-o', series, '--steps', str(args.steps), '--size', str(args.size), '--type', 'f32'],
                   check=True, stdout=subprocess.DEVNULL)
    print('machine: %d cores (%s); load before: %s' % (os.cpu_count(), open('/proc/cpuinfo').read().split('model name')[1].split('\n')[0].strip(': '),
                                                       open('/proc/loadavg').read().split()[:3]))
    print('series: %d steps of %d^3 f32, image %dx%d, -P %d' % (args.steps, args.size, args.image, args.image, args.P))
    log = os.path.join(tmp, 'explore.log')
    p, port = start_explore(tvvr, series, args, log)
    for s in (0, 1, 2):  # warm-up: the nodes' first bricks and images
        curl_view(port, 'step=%d&azimuth=%d' % (s, 10 * s))

    # A. one at a time with curl
    step_and_camera = [curl_view(port, 'step=%d&azimuth=%d&elevation=%d' % ((3 + 5 * i) % args.steps, 17 * i, 10 + i))
                       for i in range(20)]
    camera_only = [curl_view(port, 'azimuth=%d&elevation=%d&zoom=%.2f' % (9 * i, 20 - i, 1 + 0.02 * i)) for i in range(20)]
    print('A. GET /api/view, step and camera change: median %.1f ms, min %.1f, max %.1f (20 views)' %
          (1e3 * q(step_and_camera), 1e3 * min(step_and_camera), 1e3 * max(step_and_camera)))
    print('A. GET /api/view, camera only (bricks kept): median %.1f ms, min %.1f, max %.1f (20 views)' %
          (1e3 * q(camera_only), 1e3 * min(camera_only), 1e3 * max(camera_only)))
    print('A.   where the step-and-camera views\' time went: ' + stage_line(server_timings[3:23]))
    print('A.   where the camera-only views\' time went: ' + stage_line(server_timings[23:43]))

    # B. a drag: one view change every 16 ms (the target's), then every 4 ms (faster than frames
    # come: what the pipeline itself delivers, the views coalescing)
    for every_ms in (16, 4):
        drag(port, args, every_ms)

    # C. a step not in memory
    reads, views = [], []
    # Steps far apart and not in one direction: neither kept nor read ahead.
    for s in (12, 2, 9, 0, 14):
        f = sorted(os.listdir(series))[s % args.steps]
        t = time.perf_counter()
        with open(os.path.join(series, f), 'rb') as fh:
            while fh.read(1 << 22):
                pass
        reads.append(time.perf_counter() - t)
        views.append(curl_view(port, 'step=%d' % (s % args.steps)))
    print('C. a step not in memory: view %.1f ms (median of 5), the step file read (page cache) %.1f ms: %.1f ms over the read' %
          (1e3 * q(views), 1e3 * q(reads), 1e3 * (q(views) - q(reads))))
    print('C.   where their time went: ' + stage_line(server_timings[-5:]))
    hwm = [l for l in open('/proc/%d/status' % p.pid) if l.startswith('VmHWM:')]
    p.terminate()
    p.wait()
    text = open(log).read()
    print('explore: peak RSS %s; exit %d; %s' % (hwm[0].split(':')[1].strip() if hwm else '?', p.returncode,
                                                [l for l in text.splitlines() if l.startswith('tvvr: explore')]))

    # The stages of the same frames in a render: ray cast and composite per frame.
    if args.no_render:
        shutil.rmtree(tmp)
        return
    m = os.path.join(tmp, 'm.csv')
    subprocess.run([tvvr, 'render', series, '-P', str(args.P), '-L', '1', '--image', '%dx%d' % (args.image, args.image),
                    '--no-output', '-q', '--metrics', m], check=True)
    rows = list(csv.DictReader(open(m)))
    init = [float(r['init_end_s']) - float(r['distributed_s']) for r in rows]
    cast = [float(r['raycast_end_s']) - float(r['init_end_s']) for r in rows]
    comp = [float(r['composite_end_s']) - float(r['raycast_end_s']) for r in rows]
    print('render -P %d -L 1 of the same steps: per frame init %.1f ms, ray cast %.1f ms, composite %.1f ms (medians)' %
          (args.P, 1e3 * q(init), 1e3 * q(cast), 1e3 * q(comp)))
    print('load after: %s' % open('/proc/loadavg').read().split()[:3])
    shutil.rmtree(tmp)


if __name__ == '__main__':
    main()

#!/usr/bin/env python3
"""What --serve costs a run: the same render without the live view, with it and no client, and
with it and N clients connected through the whole run (half WebSockets reading every pushed
frame, half polling /api/frames and /frames/latest.png once a second as the page's fallback
does, or as often as --poll-interval says), alternated run by run so a drifting load hits
every variant alike.
Prints one CSV row per run and the medians of overall_s (the run's own clock, as --summary
writes it) and of the process's wall time, with their ratios to the run without --serve.
The clients run on the same machine as the render (here: its 2 cores), so their own CPU is
counted in the overhead, which a remote browser would not cost.

    flock -x /tmp/tvvr-cpu.lock bench/serve_overhead.py BUILD_DIR [--runs 11] [--clients 20]
        [--steps 192] [--size 64] [-P 2] [-L 2] [--format png|exr]
        [--poll-interval 1]
"""
import argparse, base64, csv, os, re, resource, socket, statistics, subprocess, sys, tempfile, threading, time


def ws_reader(port, stop, counts, i, upgraded):
    """A WebSocket client as a browser is one: reads every message, answers pings, and answers
    the server's close (at the end of the run) with its own, so the close handshake is done."""
    s = socket.create_connection(('127.0.0.1', port))
    key = base64.b64encode(os.urandom(16)).decode()
    # The Host a browser sends for the page of http://127.0.0.1:PORT/ (the server refuses others).
    s.sendall(('GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n'
               'Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n' % (port, key)).encode())
    s.settimeout(0.5)
    buf, head = b'', True

    def send(opcode, payload):  # a masked client frame (zero key), payload under 126 bytes
        s.sendall(bytes([0x80 | opcode, 0x80 | len(payload)]) + b'\0\0\0\0' + payload)

    while not stop.is_set():
        try:
            b = s.recv(1 << 16)
        except socket.timeout:
            continue
        except OSError:
            break
        if not b:
            break
        counts[i] += len(b)
        buf += b
        if head:
            end = buf.find(b'\r\n\r\n')
            if end < 0:
                continue
            upgraded[i] = int(buf.startswith(b'HTTP/1.1 101'))
            buf, head = buf[end + 4:], False
        while len(buf) >= 2:
            op, n, at = buf[0] & 0x0f, buf[1] & 0x7f, 2
            if n == 126:
                if len(buf) < 4:
                    break
                n, at = int.from_bytes(buf[2:4], 'big'), 4
            elif n == 127:
                if len(buf) < 10:
                    break
                n, at = int.from_bytes(buf[2:10], 'big'), 10
            if len(buf) < at + n:
                break
            payload, buf = buf[at:at + n], buf[at + n:]
            if op == 9:
                send(10, payload[:125])
            elif op == 8:
                try:
                    send(8, payload[:2])
                except OSError:
                    pass
                s.close()
                return
    s.close()


def poller(port, stop, counts, i, upgraded, interval):
    while not stop.is_set():
        for path in ('/api/frames', '/frames/latest.png'):
            try:
                s = socket.create_connection(('127.0.0.1', port), timeout=5)
                s.sendall(('GET %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nConnection: close\r\n\r\n' % (path, port)).encode())
                while True:
                    b = s.recv(1 << 16)
                    if not b:
                        break
                    counts[i] += len(b)
                s.close()
            except OSError:
                pass
        time.sleep(interval)


def one_run(tvvr, series, out, summary, serve, clients, P, L, fmt, poll=1.0):
    cmd = [tvvr, 'render', series, '-o', out, '-P', str(P), '-L', str(L), '--format', fmt, '-q', '--summary', summary]
    if serve:
        cmd += ['--serve', '127.0.0.1:0', '--serve-max-connections', str(clients + 8)]
    t0 = time.monotonic()
    own0 = resource.getrusage(resource.RUSAGE_SELF)
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    stop, threads, counts, upgraded = threading.Event(), [], [0] * clients, [0] * clients
    if serve:
        line = p.stderr.readline()
        port = int(re.search(r':(\d+)/', line).group(1))
        for i in range(clients):
            if i % 2 == 0:
                t = threading.Thread(target=ws_reader, args=(port, stop, counts, i, upgraded), daemon=True)
            else:
                t = threading.Thread(target=poller, args=(port, stop, counts, i, upgraded, poll), daemon=True)
            t.start()
            threads.append(t)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)  # the render's own CPU time, server thread included
    p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - t0
    stop.set()
    for t in threads:
        t.join(5)
    own1 = resource.getrusage(resource.RUSAGE_SELF)  # this process: the clients (and the bench)
    cpu = usage.ru_utime + usage.ru_stime
    client_cpu = own1.ru_utime + own1.ru_stime - own0.ru_utime - own0.ru_stime
    if p.returncode != 0:
        sys.exit('tvvr render failed: ' + err)
    with open(summary) as f:
        rows = list(csv.DictReader(f))
    return float(rows[-1]['overall_s']), wall, sum(counts), sum(upgraded), cpu, client_cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('build')
    ap.add_argument('--runs', type=int, default=11)
    ap.add_argument('--clients', type=int, default=20)
    ap.add_argument('--steps', type=int, default=192)
    ap.add_argument('--size', type=int, default=64)
    ap.add_argument('-P', type=int, default=2)
    ap.add_argument('-L', type=int, default=2)
    ap.add_argument('--poll-interval', type=float, default=1.0, help='seconds between two polls of a polling client (the page: 1)')
    ap.add_argument('--format', default='png', help='the frames the run writes: png (the server sends those files) or exr (it encodes PNGs)')
    a = ap.parse_args()
    tvvr = os.path.join(a.build, 'tvvr')
    variants = [('none', False, 0), ('serve', True, 0), ('clients', True, a.clients)]
    with tempfile.TemporaryDirectory() as d:
        series = os.path.join(d, 'series')
        subprocess.run([tvvr, 'synth', '-o', series, '--steps', str(a.steps), '--size', str(a.size)], check=True,
                       stdout=subprocess.DEVNULL)
        one_run(tvvr, series, os.path.join(d, 'out'), os.path.join(d, 'summary.csv'), False, 0, a.P, a.L, a.format)  # warm-up
        overall = {v[0]: [] for v in variants}
        wall = {v[0]: [] for v in variants}
        cpu = {v[0]: [] for v in variants}
        client_cpu = {v[0]: [] for v in variants}
        print('run,variant,clients,overall_s,wall_s,render_cpu_s,client_cpu_s,client_bytes,websockets_open,loadavg1')
        for r in range(a.runs):
            order = variants[r % 3:] + variants[:r % 3]  # rotated, so no variant always follows another
            for name, serve, clients in order:
                t, w, b, ws, c, cc = one_run(tvvr, series, os.path.join(d, 'out'), os.path.join(d, 'summary.csv'), serve, clients,
                                      a.P, a.L, a.format, a.poll_interval)
                overall[name].append(t)
                wall[name].append(w)
                cpu[name].append(c)
                client_cpu[name].append(cc)
                print('%d,%s,%d,%.4f,%.4f,%.3f,%.3f,%d,%d,%.2f' % (r, name, clients, t, w, c, cc, b, ws, os.getloadavg()[0]),
                      flush=True)
        base_o, base_w = statistics.median(overall['none']), statistics.median(wall['none'])
        for name, _, clients in variants:
            mo, mw = statistics.median(overall[name]), statistics.median(wall[name])
            print('# %-7s (%2d clients): median overall_s %.4f (ratio %.3f), median wall_s %.4f (ratio %.3f), '
                  'median CPU s of the render %.3f, of the clients %.3f, %d runs'
                  % (name, clients, mo, mo / base_o, mw, mw / base_w, statistics.median(cpu[name]),
                     statistics.median(client_cpu[name]), len(overall[name])))
        print('# --format %s, %d steps of %d^3, -P %d -L %d, polling every %g s'
              % (a.format, a.steps, a.size, a.P, a.L, a.poll_interval))
        print('# load average %s' % ' '.join('%.2f' % x for x in os.getloadavg()))


if __name__ == '__main__':
    main()

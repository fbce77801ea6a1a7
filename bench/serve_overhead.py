#!/usr/bin/env python3
"""What --serve costs a run: the same render with and without the live view, 20 clients
connected through the whole run (half WebSockets reading every pushed frame, half polling
/api/frames and /frames/latest.png as the page's fallback does), interleaved, several times.
Prints one CSV row per run and the median overall_s of each variant with their ratio.

    bench/serve_overhead.py BUILD_DIR [--runs 5] [--clients 20] [--steps 48] [--size 64]
"""
import argparse, base64, csv, os, re, socket, statistics, subprocess, sys, tempfile, threading, time


def ws_reader(port, stop, counts, i):
    s = socket.create_connection(('127.0.0.1', port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(('GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n'
               'Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n' % key).encode())
    s.settimeout(0.5)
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
    s.close()


def poller(port, stop, counts, i):
    while not stop.is_set():
        for path in ('/api/frames', '/frames/latest.png'):
            try:
                s = socket.create_connection(('127.0.0.1', port), timeout=5)
                s.sendall(('GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n' % path).encode())
                while True:
                    b = s.recv(1 << 16)
                    if not b:
                        break
                    counts[i] += len(b)
                s.close()
            except OSError:
                pass
        time.sleep(0.2)


def one_run(tvvr, series, out, summary, serve, clients):
    cmd = [tvvr, 'render', series, '-o', out, '-P', '2', '-L', '2', '--format', 'png', '-q', '--summary', summary]
    if serve:
        cmd += ['--serve', '127.0.0.1:0', '--serve-max-connections', str(clients + 8)]
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    stop, threads, counts = threading.Event(), [], [0] * clients
    if serve:
        line = p.stderr.readline()
        port = int(re.search(r':(\d+)/', line).group(1))
        for i in range(clients):
            f = ws_reader if i % 2 == 0 else poller
            t = threading.Thread(target=f, args=(port, stop, counts, i), daemon=True)
            t.start()
            threads.append(t)
    err = p.stderr.read()
    p.wait()
    stop.set()
    for t in threads:
        t.join(5)
    if p.returncode != 0:
        sys.exit('tvvr render failed: ' + err)
    with open(summary) as f:
        rows = list(csv.DictReader(f))
    return float(rows[-1]['overall_s']), sum(counts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('build')
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--clients', type=int, default=20)
    ap.add_argument('--steps', type=int, default=48)
    ap.add_argument('--size', type=int, default=64)
    a = ap.parse_args()
    tvvr = os.path.join(a.build, 'tvvr')
    with tempfile.TemporaryDirectory() as d:
        series = os.path.join(d, 'series')
        subprocess.run([tvvr, 'synth', '-o', series, '--steps', str(a.steps), '--size', str(a.size)], check=True,
                       stdout=subprocess.DEVNULL)
        times = {False: [], True: []}
        print('run,serve,clients,overall_s,client_bytes,loadavg1')
        for r in range(a.runs):
            for serve in (False, True):  # interleaved, so drifting load hits both alike
                t, b = one_run(tvvr, series, os.path.join(d, 'out'), os.path.join(d, 'summary.csv'), serve, a.clients)
                times[serve].append(t)
                print('%d,%d,%d,%.4f,%d,%.2f' % (r, serve, a.clients if serve else 0, t, b, os.getloadavg()[0]))
        base, live = statistics.median(times[False]), statistics.median(times[True])
        print('# median overall_s without --serve %.4f, with %d clients %.4f: ratio %.3f (load average %s)'
              % (base, a.clients, live, live / base, ' '.join('%.2f' % x for x in os.getloadavg())))


if __name__ == '__main__':
    main()

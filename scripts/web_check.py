#!/usr/bin/env python3
"""Open the web build of the teaching scene in headless Chromium and check it, through the DevTools
protocol (a small WebSocket client: the standard library only).

    web_check.py URL OUT.png [--timeout SECONDS] [--after SECONDS]

Loads URL, collects the page's console and exceptions, waits until the scene logs its first impact
report ("impact report" in a console message, written by panda_plate's report logger), waits --after
seconds more (default 3), takes a screenshot into OUT.png and exits 0. Exits 1 when the page shows a
panic ("panicked at" in the console) or an uncaught exception, when no impact is reported within
--timeout seconds (default 600), or when the screenshot cannot be taken. The PNG is checked for a
blank or black page afterwards by examples/png_check.rs (scripts/web_check.sh)."""
import base64, json, os, shutil, socket, struct, subprocess, sys, tempfile, time, urllib.request

def fail(msg):
    print(f"web_check: {msg}", file=sys.stderr)
    sys.exit(1)

class Ws:
    """A minimal RFC 6455 client: text frames, masked from the client, any length, fragments joined."""
    def __init__(self, url):
        assert url.startswith("ws://")
        host_port, path = url[5:].split("/", 1)
        host, port = host_port.split(":")
        self.s = socket.create_connection((host, int(port)), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        req = (f"GET /{path} HTTP/1.1\r\nHost: {host_port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n")
        self.s.sendall(req.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.s.recv(4096)
            if not chunk:
                fail("DevTools closed the connection during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            fail(f"DevTools refused the WebSocket: {head[:200]!r}")
        self.buf = head.split(b"\r\n\r\n", 1)[1]

    def send(self, obj):
        data = json.dumps(obj).encode()
        n = len(data)
        head = bytes([0x81])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.s.recv(1 << 20)
            if not chunk:
                fail("DevTools closed the connection")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        parts = []
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            mask = self._read(4) if b1 & 0x80 else None
            data = self._read(n)
            if mask:
                data = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
            op = b0 & 0x0F
            if op == 0x8:
                fail("DevTools closed the WebSocket")
            if op in (0x9, 0xA):  # ping / pong: not expected from DevTools, skip
                continue
            parts.append(data)
            if b0 & 0x80:
                return json.loads(b"".join(parts))

def main():
    args = sys.argv[1:]
    if len(args) < 2:
        fail("usage: web_check.py URL OUT.png [--timeout SECONDS] [--after SECONDS]")
    url, out = args[0], args[1]
    timeout, after = 600.0, 3.0
    i = 2
    while i < len(args):
        if args[i] == "--timeout":
            timeout = float(args[i + 1]); i += 2
        elif args[i] == "--after":
            after = float(args[i + 1]); i += 2
        else:
            fail(f"unknown option {args[i]}")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        fail("chromium is not installed")
    profile = tempfile.mkdtemp(prefix="web_check_")
    port = 9300 + os.getpid() % 500
    proc = subprocess.Popen(
        [chromium, "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--window-size=1280,720", f"--remote-debugging-port={port}", f"--user-data-dir={profile}",
         "--no-first-run", "--disable-gpu-sandbox", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        ws_url = None
        for _ in range(200):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=2) as r:
                    pages = [p for p in json.load(r) if p.get("type") == "page"]
                if pages:
                    ws_url = pages[0]["webSocketDebuggerUrl"]
                    break
            except OSError:
                pass
            time.sleep(0.1)
        if not ws_url:
            fail("no DevTools page after 20 s")
        ws = Ws(ws_url)
        next_id = [0]
        def call(method, params=None):
            next_id[0] += 1
            ws.send({"id": next_id[0], "method": method, "params": params or {}})
            return next_id[0]
        call("Runtime.enable")
        call("Page.enable")
        call("Page.navigate", {"url": url})
        start = time.time()
        impact_at = None
        shot_id = None
        console = []
        ws.s.settimeout(5)
        while True:
            now = time.time()
            if shot_id is None and impact_at is None and now - start > timeout:
                tail = "\n  ".join(console[-10:])
                fail(f"no impact report within {timeout:.0f} s; last console lines:\n  {tail}")
            if shot_id is None and impact_at is not None and now - impact_at >= after:
                shot_id = call("Page.captureScreenshot", {"format": "png"})
            try:
                msg = ws.recv()
            except socket.timeout:
                continue
            method = msg.get("method")
            if method == "Runtime.consoleAPICalled":
                text = " ".join(str(a.get("value", a.get("description", ""))) for a in msg["params"]["args"])
                console.append(f"[{msg['params']['type']}] {text}")
                if "panicked at" in text:
                    fail(f"the page panicked: {text[:2000]}")
                if impact_at is None and "impact report" in text:
                    impact_at = time.time()
                    print(f"web_check: first impact reported {impact_at - start:.1f} s after loading: {text[:200]}")
            elif method == "Runtime.exceptionThrown":
                d = msg["params"]["exceptionDetails"]
                text = d.get("exception", {}).get("description") or d.get("text", "")
                # Bevy's winit event loop hands control back to the browser by throwing this
                if "Using exceptions for control flow" not in text:
                    fail(f"uncaught exception in the page: {text[:2000]}")
            elif shot_id is not None and msg.get("id") == shot_id:
                if "error" in msg:
                    fail(f"screenshot failed: {msg['error']}")
                data = base64.b64decode(msg["result"]["data"])
                tmp = out + ".tmp"
                with open(tmp, "wb") as f:
                    f.write(data)
                os.replace(tmp, out)
                print(f"web_check: screenshot {out} ({len(data)} bytes) {time.time() - start:.1f} s after loading")
                fps = [l for l in console if "frames/s" in l]
                if fps:
                    print(f"web_check: {fps[-1]}")
                return
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        shutil.rmtree(profile, ignore_errors=True)

if __name__ == "__main__":
    main()

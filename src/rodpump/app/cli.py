"""``rodpump serve``: the browser GUI and REST API on http://127.0.0.1:8765/."""

from __future__ import annotations

import errno
import socket
import sys

from rodpump.cli import float_in, int_in
from rodpump.errors import ParameterError


def add_commands(sub, well_args) -> None:
    sp = sub.add_parser("serve", help="browser GUI and REST API (http://127.0.0.1:8765/)",
                        description="Start the browser GUI and its REST API (OpenAPI at /docs). "
                                    "Binds to 127.0.0.1 unless --host says otherwise.")
    sp.add_argument("--host", default="127.0.0.1",
                    help="interface to bind (default 127.0.0.1; 0.0.0.0 exposes the server "
                         "to the network)")
    sp.add_argument("--port", type=int_in(0, 65535), default=8765,
                    help="TCP port (default 8765; 0: any free)")
    sp.add_argument("--workers", type=int_in(1, 64), default=2,
                    help="simulation worker processes (default 2)")
    sp.add_argument("--max-sim-time", type=float_in(0, 86400, "s", lo_open=True), default=600.0, metavar="S",
                    help="longest simulated time one request may ask for [s] (default 600)")
    sp.add_argument("--fleet-db", default=None,
                    help="fleet store behind /fleet and /api/fleet (a SQLite file or a "
                         "postgresql+psycopg:// URL; default $RODPUMP_FLEET_DB)")
    sp.add_argument("--allowed-host", action="append", default=[], metavar="NAME",
                    help="a further Host header name the server answers (repeatable; the "
                         "loopback names and the bound address are always accepted; with "
                         "--host 0.0.0.0 give the names clients use, e.g. the machine's name)")
    sp.add_argument("--quiet", action="store_true", help="no access log")
    sp.set_defaults(func=_cmd_serve)


def _cmd_serve(args) -> int:
    try:
        infos = socket.getaddrinfo(args.host, args.port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as e:
        raise ParameterError(f"--host = {args.host!r} is not a usable address ({e})") from None
    # bind once here, so that a port in use is a one-line error and --port 0 works
    fam, _, _, _, addr = infos[0]
    sock = socket.socket(fam, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(addr)
    except OSError as e:
        sock.close()
        opt = "--host" if e.errno == errno.EADDRNOTAVAIL else "--port"   # not this machine's
        raise ParameterError(f"{opt} = {getattr(args, opt[2:])}: cannot listen on "
                             f"{args.host}:{args.port} ({e.strerror or e})") from None
    sock.listen(128)
    host, port = sock.getsockname()[:2]

    import uvicorn

    from rodpump.app.guard import allowed_hosts_for
    from rodpump.app.server import create_app
    from rodpump.app.service import Limits

    if args.fleet_db is not None:
        from rodpump.fleet.store import open_store

        try:
            open_store(args.fleet_db).close()   # a bad store is a one-line error before serving
        except ParameterError as e:              # the store names its option --db
            raise ParameterError(str(e).replace("--db = ", "--fleet-db = ", 1)) from None
    for h in args.allowed_host:
        if not h or any(c in h for c in "/@ ,*") or h != h.strip():
            raise ParameterError(f"--allowed-host = {h!r} is not a host name or address")
    hosts = allowed_hosts_for(args.host, args.allowed_host)
    app = create_app(workers=args.workers, limits=Limits(max_sim_time_s=args.max_sim_time),
                     fleet_db=args.fleet_db, allowed_hosts=hosts)
    shown = f"[{host}]" if ":" in host else host
    print(f"rodpump: serving the GUI at http://{shown}:{port}/ (API docs at /docs); "
          f"{args.workers} worker(s); Ctrl-C stops", file=sys.stderr, flush=True)
    if host not in ("127.0.0.1", "::1", "localhost"):
        print("rodpump: warning: the server is reachable from the network and has no "
              f"authentication; it answers requests for the host names {', '.join(hosts)}",
              file=sys.stderr, flush=True)
    config = uvicorn.Config(app, log_level="warning", access_log=not args.quiet)
    server = uvicorn.Server(config)
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        pass
    finally:
        sock.close()
    return 0

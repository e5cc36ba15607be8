# visroad: `make demo` runs the main job on the embedded simulator;
# `make test` runs formatting, lints and every test. Both install what they
# need on a fresh Debian machine first.

CARGO ?= cargo
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEMO_OUT ?= demo-out
DEMO_N ?= 600
# iproute2: `ip`, for the ROS 2 tests' network namespace (docs/ros2.md).
APT_PACKAGES := libclang-dev pkg-config python3-venv iproute2
# make install: PREFIX/DESTDIR as usual; BIN=path installs that binary
# instead of building the release one (the systemd unit test does this).
PREFIX ?= /usr
SYSCONFDIR ?= /etc
DESTDIR ?=
BIN ?=

.PHONY: all build demo test deps fmt clippy bench clean install docs deb pyclient

all: build

# System packages the V4L2 and iceoryx2 bindings need (bindgen → libclang),
# python3-venv for the Python client's bindings, and systemd-analyze for the
# unit-file test.
deps:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	command -v systemd-analyze >/dev/null || missing="$$missing systemd"; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  $(SUDO) apt-get update -qq && $(SUDO) DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
	@command -v $(CARGO) >/dev/null || { echo "cargo not found: install Rust (https://rustup.rs)"; exit 1; }
	@$(CARGO) fmt --version >/dev/null 2>&1 || rustup component add rustfmt
	@$(CARGO) clippy --version >/dev/null 2>&1 || rustup component add clippy

build: deps
	$(CARGO) build --release --bin visroad

demo: build
	./scripts/demo.sh ./target/release/visroad $(DEMO_OUT) $(DEMO_N)

# The binary, the hardened systemd unit, its sysusers.d/tmpfiles.d files and
# the configuration template. Install never builds, so `make && sudo make
# install` works with root's PATH (no cargo there). An existing
# /etc/visroad/visroad.toml holds this machine's calibration: it is kept, and
# the new template lands beside it.
INSTALL_BIN = $(or $(BIN),target/release/visroad)
install:
	@[ -x $(INSTALL_BIN) ] || { echo "make install: $(INSTALL_BIN) is missing: run \`make\` first (as yourself), or give BIN=path" >&2; exit 1; }
	install -Dm0755 $(INSTALL_BIN) $(DESTDIR)$(PREFIX)/bin/visroad
	install -d $(DESTDIR)$(PREFIX)/lib/systemd/system
	sed 's|/usr/bin/visroad|$(PREFIX)/bin/visroad|; s|file:///usr/share/|file://$(PREFIX)/share/|; s|/etc/visroad/|$(SYSCONFDIR)/visroad/|' \
	  systemd/visroad.service > $(DESTDIR)$(PREFIX)/lib/systemd/system/visroad.service
	chmod 0644 $(DESTDIR)$(PREFIX)/lib/systemd/system/visroad.service
	install -Dm0644 systemd/visroad.conf $(DESTDIR)$(PREFIX)/lib/tmpfiles.d/visroad.conf
	install -Dm0644 systemd/visroad.sysusers $(DESTDIR)$(PREFIX)/lib/sysusers.d/visroad.conf
	install -Dm0644 README.md $(DESTDIR)$(PREFIX)/share/doc/visroad/README.md
	install -m0644 LICENSE-MIT LICENSE-APACHE $(DESTDIR)$(PREFIX)/share/doc/visroad/
	install -m0644 systemd/live-view.conf $(DESTDIR)$(PREFIX)/share/doc/visroad/
	install -m0644 systemd/ros2.conf $(DESTDIR)$(PREFIX)/share/doc/visroad/
	cp -r docs $(DESTDIR)$(PREFIX)/share/doc/visroad/
	$(INSTALL_BIN) generate man --out $(DESTDIR)$(PREFIX)/share/man/man1
	@tmp=$$(mktemp -d) && $(INSTALL_BIN) generate completions --out $$tmp && \
	  install -Dm0644 $$tmp/visroad.bash $(DESTDIR)$(PREFIX)/share/bash-completion/completions/visroad && \
	  install -Dm0644 $$tmp/_visroad $(DESTDIR)$(PREFIX)/share/zsh/vendor-completions/_visroad && \
	  install -Dm0644 $$tmp/visroad.fish $(DESTDIR)$(PREFIX)/share/fish/vendor_completions.d/visroad.fish && \
	  rm -r $$tmp
	@conf=$(DESTDIR)$(SYSCONFDIR)/visroad/visroad.toml; \
	if [ -e $$conf ]; then \
	  install -Dm0644 calibration/lab-template.toml $$conf.new; \
	  echo "kept $$conf; the new template is $$conf.new"; \
	else \
	  install -Dm0644 calibration/lab-template.toml $$conf; \
	fi
	@[ -n "$(DESTDIR)" ] || echo "next: systemd-sysusers; systemd-tmpfiles --create visroad.conf; systemctl daemon-reload (README: Install (systemd))"

# A Debian package of what `make install` lays out, in target/debian/
# (cargo-deb, installed on first use; the package's metadata is in Cargo.toml).
deb: build
	@command -v cargo-deb >/dev/null || $(CARGO) install cargo-deb --locked
	rm -rf target/assets
	target/release/visroad generate man --out target/assets/man
	target/release/visroad generate completions --out target/assets/completions
	$(CARGO) deb --no-build --dbgsym -p visroad

# iceoryx2's Python bindings (the version the daemon links) in target/py-venv,
# for examples/python and its test; without them that test says it skipped.
PY_VENV := target/py-venv
pyclient: deps
	@if ! $(PY_VENV)/bin/python -c "import iceoryx2" 2>/dev/null; then \
	  (python3 -m venv $(PY_VENV) && $(PY_VENV)/bin/pip install -q iceoryx2==0.10.0) || \
	  echo "warning: could not install iceoryx2's Python bindings: the Python client test will be skipped"; \
	fi

fmt:
	$(CARGO) fmt --all --check

# docs/cli.md from the binary's --help (a test fails when they disagree).
docs: build
	./scripts/cli-docs.sh ./target/release/visroad

clippy: deps
	$(CARGO) clippy --workspace --all-targets -- -D warnings

test: deps fmt clippy pyclient
	$(CARGO) test --workspace

bench: deps
	$(CARGO) bench --workspace

clean:
	$(CARGO) clean
	rm -rf $(DEMO_OUT)

# Fuzzing (issue 23): every cargo-fuzz target in fuzz/ for FUZZ_SECONDS
# each, from corpora fuzz/seed.sh makes with the debug binary. cargo-fuzz
# passes nightly flags (-Z sanitizer); RUSTC_BOOTSTRAP=1 lets the stable
# toolchain take them. One job at nice 19, so the machine stays usable.
# A crash stops the run; its input is in fuzz/artifacts/TARGET/.
FUZZ_SECONDS ?= 600
FUZZ_TARGETS ?= model recording config joints_csv ipc_goal mjpeg png
FUZZ_SANITIZER ?= address
.PHONY: fuzz
fuzz: deps
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked
	$(CARGO) build --bin visroad
	./fuzz/seed.sh target/debug/visroad
	@scratch=$$(mktemp -d); trap 'rm -rf "$$scratch"' EXIT; \
	for t in $(FUZZ_TARGETS); do \
	  echo "== fuzz $$t for $(FUZZ_SECONDS) s"; \
	  ( cd fuzz && TMPDIR=$$scratch RUSTC_BOOTSTRAP=1 CARGO_BUILD_JOBS=1 nice -n 19 \
	    $(CARGO) fuzz run --sanitizer $(FUZZ_SANITIZER) $$t corpus/$$t -- \
	    -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 ) || exit 1; \
	done

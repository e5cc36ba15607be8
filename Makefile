# visroad: `make demo` runs the main job on the embedded simulator;
# `make test` runs formatting, lints and every test. Both install what they
# need on a fresh Debian machine first.

CARGO ?= cargo
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEMO_OUT ?= demo-out
DEMO_N ?= 600
APT_PACKAGES := libclang-dev pkg-config

.PHONY: all build demo test deps fmt clippy bench clean

all: build

# System packages the V4L2 and iceoryx2 bindings need (bindgen → libclang).
deps:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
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

fmt:
	$(CARGO) fmt --all --check

clippy: deps
	$(CARGO) clippy --workspace --all-targets -- -D warnings

test: deps fmt clippy
	$(CARGO) test --workspace

bench: deps
	$(CARGO) bench --workspace

clean:
	$(CARGO) clean
	rm -rf $(DEMO_OUT)

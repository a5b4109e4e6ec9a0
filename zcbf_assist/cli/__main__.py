# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""`python -m zcbf_assist.cli`: the zcbf-assist command."""

import sys

from zcbf_assist.cli import main

sys.exit(main())

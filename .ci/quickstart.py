"""Print the README's quick-start commands, one a line: the first ```bash block under '## Quick start'."""

import re
import sys
from pathlib import Path

text = Path(sys.argv[1]).read_text(encoding="utf-8")
section = text.split("\n## Quick start", 1)[1].split("\n## ", 1)[0]
block = re.search(r"```bash\n(.*?)```", section, re.S)
if block is None:
    sys.exit("README.md: no ```bash block under '## Quick start'")
commands = [line.strip() for line in block.group(1).splitlines() if line.strip()]
print("\n".join(commands))

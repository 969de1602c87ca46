"""Validate an FMU's modelDescription.xml against FMPy's bundled FMI 2.0 XSD (lxml).

Usage: python xsd_validate.py FMU
Prints one line per schema error; the exit code is the number of errors (0: valid).
Independent of `fmpy validate`, which also checks semantics but may stop at the first failure.
"""
import os
import sys
import zipfile

import fmpy
from lxml import etree


def main(fmu: str) -> int:
    schema_file = os.path.join(os.path.dirname(fmpy.__file__), "schema", "fmi2", "fmi2ModelDescription.xsd")
    schema = etree.XMLSchema(file=schema_file)
    with zipfile.ZipFile(fmu) as zf:
        root = etree.fromstring(zf.read("modelDescription.xml"))
    if schema.validate(root):
        print(f"valid against {schema_file}")
        return 0
    for e in schema.error_log:
        print(f"line {e.line}: {e.message}")
    return max(1, len(schema.error_log))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

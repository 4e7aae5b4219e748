"""Checks the console's OpenAPI document, and the API's real answers against it.

usage: openapi_check.py DOCUMENT.json [METHOD PATH STATUS ANSWER.json]...

The document must pass openapi-spec-validator (the OpenAPI 3.1 schema and its
rules). Each answer must match the schema the document gives for that
operation and status, under JSON Schema 2020-12 (jsonschema, which the
validator depends on); an object described by named properties may have no
others, so that a field the document does not describe is found too. Prints
one line per check and exits 1 on the first failure.
"""

import copy
import json
import sys

import jsonschema
from openapi_spec_validator import validate


def strict(schema, inside_all_of=False):
    """The schema with `unevaluatedProperties: false` on every object that
    lists its properties, except the parts of an `allOf` (their siblings
    evaluate the other properties), whose whole gets it instead."""
    if isinstance(schema, list):
        return [strict(s, inside_all_of) for s in schema]
    if not isinstance(schema, dict):
        return schema
    out = {}
    for key, value in schema.items():
        if key == "allOf":
            out[key] = [strict(s, True) for s in value]
        elif key in ("properties", "$defs", "schemas", "patternProperties"):
            out[key] = {k: strict(v) for k, v in value.items()}
        else:
            out[key] = strict(value)
    closes = "properties" in schema or "allOf" in schema
    if closes and not inside_all_of and "additionalProperties" not in schema:
        out["unevaluatedProperties"] = False
    return out


def response_schema(document, method, path, status):
    operation = document["paths"][path][method.lower()]
    response = operation["responses"][status]
    if "$ref" in response:
        name = response["$ref"].rsplit("/", 1)[-1]
        response = document["components"]["responses"][name]
    return response["content"]["application/json"]["schema"]


def main(arguments):
    with open(arguments[0], encoding="utf-8") as f:
        document = json.load(f)
    validate(document)
    print("valid OpenAPI", document["openapi"])
    # Components that are parts of an allOf elsewhere stay open, since their
    # siblings describe the rest of the object.
    parts = set()
    for schema in document.get("components", {}).get("schemas", {}).values():
        for part in schema.get("allOf", []):
            if "$ref" in part:
                parts.add(part["$ref"].rsplit("/", 1)[-1])
    components = copy.deepcopy(document.get("components", {}))
    components["schemas"] = {
        name: (schema if name in parts else strict(schema))
        for name, schema in components.get("schemas", {}).items()
    }
    checks = arguments[1:]
    if len(checks) % 4 != 0:
        sys.exit("each answer is METHOD PATH STATUS FILE")
    for i in range(0, len(checks), 4):
        method, path, status, file = checks[i : i + 4]
        with open(file, encoding="utf-8") as f:
            answer = json.load(f)
        schema = {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "components": components,
            "allOf": [strict(response_schema(document, method, path, status))],
        }
        try:
            jsonschema.Draft202012Validator(schema).validate(answer)
        except jsonschema.ValidationError as e:
            place = "/".join(str(p) for p in e.absolute_path)
            sys.exit(f"{method} {path} {status}: at `{place}`: {e.message}")
        print(f"{method} {path} {status}: the answer matches its schema")


if __name__ == "__main__":
    main(sys.argv[1:])

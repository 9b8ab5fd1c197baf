#!/usr/bin/python3
"""What grpcurl does first, without grpcurl (not packaged in Debian):

  reflection_client.py HOST:PORT

lists the services through gRPC server reflection (grpc.reflection.v1alpha),
fetches the file descriptor of materialgan.v1.MaterialGan from the server,
builds GetServerInfoRequest from that descriptor alone (no generated code)
and calls GetServerInfo. Prints one JSON object: services, methods and the
answer. Run by tests/service/reflection_test.cc.
"""

import json
import sys

import grpc
from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory

REFLECTION = "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo"
SERVICE = "materialgan.v1.MaterialGan"


def varint(n):
    out = bytearray()
    while True:
        byte, n = n & 0x7F, n >> 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def string_field(number, text):
    data = text.encode()
    return varint(number << 3 | 2) + varint(len(data)) + data


def fields(data):
    """(field number, bytes) of the length-delimited fields of a message."""
    i, out = 0, []
    while i < len(data):
        key, i = read_varint(data, i)
        number, wire = key >> 3, key & 7
        if wire == 2:
            length, i = read_varint(data, i)
            out.append((number, data[i:i + length]))
            i += length
        elif wire == 0:
            _, i = read_varint(data, i)
        else:
            raise ValueError(f"unexpected wire type {wire}")
    return out


def read_varint(data, i):
    shift = value = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if not byte & 0x80:
            return value, i


def reflect(channel, request):
    """One ServerReflectionRequest (ServerReflectionRequest fields: 4
    file_containing_symbol, 7 list_services) -> the response's fields."""
    call = channel.stream_stream(REFLECTION, request_serializer=lambda b: b,
                                 response_deserializer=lambda b: b)
    response = next(iter(call(iter([request]), timeout=10)))
    parsed = dict(fields(response))
    if 7 in parsed:  # error_response
        raise RuntimeError(f"reflection error: {parsed[7]!r}")
    return parsed


def main():
    channel = grpc.insecure_channel(sys.argv[1])
    listed = reflect(channel, string_field(7, ""))[6]  # list_services_response
    services = sorted(dict(fields(s))[1].decode() for _, s in fields(listed))

    files = reflect(channel, string_field(4, SERVICE))[4]  # file_descriptor_response
    pool = descriptor_pool.DescriptorPool()
    protos = [descriptor_pb2.FileDescriptorProto.FromString(b) for _, b in fields(files)]
    # Dependencies first: add until every file went in.
    while protos:
        for proto in list(protos):
            try:
                pool.Add(proto)
                protos.remove(proto)
            except TypeError:
                continue
    service = pool.FindServiceByName(SERVICE)
    method = service.methods_by_name["GetServerInfo"]
    factory = message_factory.MessageFactory(pool)
    request_class = factory.GetPrototype(method.input_type)
    reply_class = factory.GetPrototype(method.output_type)
    call = channel.unary_unary(f"/{SERVICE}/GetServerInfo",
                               request_serializer=lambda m: m.SerializeToString(),
                               response_deserializer=reply_class.FromString)
    reply = call(request_class(), timeout=10)
    print(json.dumps({
        "services": services,
        "methods": [m.name for m in service.methods],
        "server_info": json.loads(json_format.MessageToJson(reply, preserving_proto_field_name=True)),
    }))


if __name__ == "__main__":
    main()

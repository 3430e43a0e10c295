"""The DDS side of the underlay: domain configuration, QoS mapping and endpoint USER_DATA.

Everything here mirrors what rmw_cyclonedds_cpp does, so that a ROS 2 Jazzy node and an
underlay node see each other as ordinary ROS 2 peers (ROS2_WIRE_FACTS.md).
"""
import ctypes
import os
import threading

from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.qos import Policy, Qos
from cyclonedds.util import duration  # noqa: F401 (re-exported)

# Loopback only: no multicast, no other interface, one unicast peer (config/cyclonedds.xml).
LOCALHOST_CONFIG = """<CycloneDDS><Domain Id="any"><General>
<Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast>
</General><Discovery><ParticipantIndex>auto</ParticipantIndex>
<MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>"""

_domains = {}


def _keep_large_buffers():
    """Stop glibc from handing every image-sized buffer back to the kernel and faulting it in
    again on the next frame (it quadruples the cost of a 640x480 image)."""
    try:
        libc = ctypes.CDLL('libc.so.6')
        libc.mallopt(-3, 64 << 20)    # M_MMAP_THRESHOLD
        libc.mallopt(-1, 256 << 20)   # M_TRIM_THRESHOLD
    except (OSError, AttributeError):
        pass


_keep_large_buffers()
_domains_lock = threading.Lock()


def discovery_config():
    """The Cyclone configuration this process should use, or None for Cyclone's own choice.

    A user's CYCLONEDDS_URI always wins (Cyclone reads it itself); otherwise we stay on
    loopback unless ROS_AUTOMATIC_DISCOVERY_RANGE asks for the network.
    """
    if os.environ.get('CYCLONEDDS_URI'):
        return None
    discovery_range = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST').upper()
    if discovery_range in ('SUBNET', 'SYSTEM_DEFAULT'):
        return None
    return LOCALHOST_CONFIG


def domain_id_from_env():
    value = os.environ.get('ROS_DOMAIN_ID', '').strip()
    if not value:
        return 0
    try:
        domain_id = int(value)
    except ValueError:
        raise ValueError(f"ROS_DOMAIN_ID is not an integer: '{value}'") from None
    if not 0 <= domain_id <= 232:
        raise ValueError(f'ROS_DOMAIN_ID must be within [0, 232], got {domain_id}')
    return domain_id


def create_participant(domain_id):
    """A DomainParticipant on `domain_id`, its domain configured once per process."""
    config = discovery_config()
    with _domains_lock:
        if config is not None and domain_id not in _domains:
            _domains[domain_id] = Domain(domain_id, config)
    qos = Qos(Policy.Userdata(data=b'enclave=/;'))
    return DomainParticipant(domain_id, qos=qos)


def delete_entity(entity):
    """Delete a Cyclone entity now rather than when Python collects it (idempotent)."""
    if entity is not None:
        entity.__del__()


def endpoint_qos(profile, user_data, reader=False):
    """A ROS QoS profile as a Cyclone Qos for a reader or writer (rmw_cyclonedds' mapping).

    rmw_cyclonedds endpoints carry no XTypes type information, so peers match on the type
    name alone and member names never matter. Ours do carry it (cyclonedds-python always
    sends it), so our readers are told to ignore member names and bounds, as rmw's would.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy

    policies = [Policy.DataRepresentation(use_cdrv0_representation=True),
                Policy.Userdata(data=user_data)]
    if profile.history == HistoryPolicy.KEEP_ALL:
        policies.append(Policy.History.KeepAll)
    elif profile.history == HistoryPolicy.KEEP_LAST:
        policies.append(Policy.History.KeepLast(max(profile.depth, 1)))
    else:
        policies.append(Policy.History.KeepLast(1))
    if profile.reliability == ReliabilityPolicy.BEST_EFFORT:
        policies.append(Policy.Reliability.BestEffort)
    else:
        policies.append(Policy.Reliability.Reliable(max_blocking_time=duration(infinite=True)))
    if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
        policies.append(Policy.Durability.TransientLocal)
    else:
        policies.append(Policy.Durability.Volatile)
    if profile.deadline.nanoseconds > 0:
        policies.append(Policy.Deadline(deadline=profile.deadline.nanoseconds))
    if profile.lifespan.nanoseconds > 0:
        policies.append(Policy.Lifespan(lifespan=profile.lifespan.nanoseconds))
    if profile.liveliness == LivelinessPolicy.MANUAL_BY_TOPIC:
        lease = profile.liveliness_lease_duration.nanoseconds or duration(infinite=True)
        policies.append(Policy.Liveliness.ManualByTopic(lease_duration=lease))
    if reader:
        policies.append(Policy.TypeConsistency.AllowTypeCoercion(
            ignore_sequence_bounds=True, ignore_string_bounds=True, ignore_member_names=True))
    return Qos(*policies)


def topic_user_data(type_hash):
    return f'typehash={type_hash};'.encode('ascii')


def service_user_data(role, csid, type_hash):
    """USER_DATA of a client's or service's reader and writer: `clientid=`/`serviceid=` first."""
    return f'{role}={csid_to_string(csid)};typehash={type_hash};'.encode('ascii')


def csid_to_string(csid):
    """rmw_cyclonedds' text form of a 16-byte client/service id: hex bytes joined by dots."""
    return f'{csid[0]:2x}' + ''.join(f'.{b:x}' for b in csid[1:])


def parse_user_data(data):
    """`k1=v1;k2=v2;` as a dict (what rmw's key_value parser accepts)."""
    out = {}
    for item in bytes(data or b'').decode('ascii', 'replace').split(';'):
        key, sep, value = item.partition('=')
        if sep:
            out[key.strip()] = value
    return out


def guid_bytes(entity):
    """The 16-byte DDS GUID of an entity: what rmw uses as its gid."""
    return entity.get_guid().bytes


def ensure_type_info(dds_type):
    """Give a type with `bytes` members the XTypes description of sequence<uint8>.

    `bytes` is the fast way to carry uint8[] (same CDR bytes, one copy), but cyclonedds'
    XTypes builder cannot describe it. So we describe a twin of the type in which every
    `bytes` is a sequence<uint8>: the same type name and the same wire format.
    """
    idl = dds_type.__idl__
    idl.populate()
    if idl._xt_data[0] is not None:
        return
    twin = _xt_twin(dds_type, {})
    if twin is not dds_type:
        twin.__idl__.fill_type_data()
        idl._xt_data = twin.__idl__._xt_data
        idl._xt_bytedata = twin.__idl__._xt_bytedata


def _xt_twin(cls, cache):
    from cyclonedds.idl import make_idl_struct
    from cyclonedds.idl.annotations import final
    if cls not in cache:
        members = {name: _xt_member(ann, cache) for name, ann in cls.__annotations__.items()}
        changed = any(members[n] is not a for n, a in cls.__annotations__.items())
        cache[cls] = (final(make_idl_struct(cls.__name__, cls.__idl_typename__, members))
                      if changed else cls)
    return cache[cls]


def _xt_member(annotation, cache):
    import typing

    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl import types as idl_types
    if annotation is bytes:
        return idl_types.sequence[idl_types.uint8]
    if isinstance(annotation, type) and issubclass(annotation, IdlStruct):
        return _xt_twin(annotation, cache)
    args = typing.get_args(annotation)
    holder = args[1] if len(args) == 2 else None
    if isinstance(holder, idl_types.sequence):
        sub = _xt_member(holder.subtype, cache)
        if sub is not holder.subtype:
            return (idl_types.sequence[sub, holder.max_length] if holder.max_length
                    else idl_types.sequence[sub])
    elif isinstance(holder, idl_types.array):
        sub = _xt_member(holder.subtype, cache)
        if sub is not holder.subtype:
            return idl_types.array[sub, holder.length]
    return annotation


class Serializer:
    """Serializes samples into one reused buffer and writes the bytes (XCDR1).

    cyclonedds-python's DataWriter.write starts from a 512-byte buffer and doubles it for
    every sample, which costs more than the copy itself for images.
    """

    def __init__(self, dds_type):
        from cyclonedds.idl._support import Buffer
        self._idl = dds_type.__idl__
        self._buffer = Buffer()

    def write(self, writer, sample):
        from cyclonedds._clayer import ddspy_write
        from cyclonedds.core import DDSException
        data = self._idl.serialize(sample, use_version_2=False, buffer=self._buffer)
        padding = -len(data) % 4
        ret = ddspy_write(writer._ref, data + b'\0' * padding if padding else data)
        if ret < 0:
            raise DDSException(ret, f'Occurred while writing a sample to {writer!r}')

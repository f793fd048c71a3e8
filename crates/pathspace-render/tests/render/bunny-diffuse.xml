<!-- A diffuse bunny (vertex normals computed as Mitsuba does: shading normals differ a little
     from the geometric ones) and a diffuse octahedron with radial vertex normals (55 degrees
     from its faces' normals) on a diffuse floor under an area light: light tracing and SPPM's
     photon pass must apply the same adjoint correction for shading normals. -->
<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="0, 0.25, 0.9" target="0, 0.09, 0" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="48"/>
        </film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale value="2"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4"/></bsdf>
    </shape>
    <shape type="obj" id="octahedron">
        <string name="filename" value="octahedron.obj"/>
        <transform name="to_world"><translate x="-0.15"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
    </shape>
    <shape type="obj" id="bunny">
        <string name="filename" value="../../../../scenes/meshes/stanford-bunny.obj"/>
        <transform name="to_world">
            <translate x="0.0168" y="-0.033" z="0.0015"/>
            <scale value="1.6"/>
            <translate x="0.1"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
    </shape>
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.15"/><rotate x="1" angle="90"/><translate x="0.2" y="0.6" z="0.3"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="20"/></emitter>
    </shape>
</scene>
